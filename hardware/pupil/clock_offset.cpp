#include "hardware/pupil/clock_offset.hpp"

#include <cmath>

namespace gpa::pupil {

ClockOffset::ClockOffset(std::size_t window) : window_(window < 1 ? 1 : window) {}

bool ClockOffset::add(const ClockRound& r) {
  if (!std::isfinite(r.sent) || !std::isfinite(r.received) || !std::isfinite(r.device) ||
      r.received < r.sent)
    return false;
  rounds_.push_back(r);
  while (rounds_.size() > window_) rounds_.pop_front();
  return true;
}

const ClockRound* ClockOffset::best() const {
  const ClockRound* b = nullptr;
  for (const ClockRound& r : rounds_)
    if (b == nullptr || r.roundTrip() < b->roundTrip()) b = &r;
  return b;
}

std::optional<double> ClockOffset::offset() const {
  if (const ClockRound* b = best()) return b->offset();
  return std::nullopt;
}

std::optional<double> ClockOffset::roundTrip() const {
  if (const ClockRound* b = best()) return b->roundTrip();
  return std::nullopt;
}

}  // namespace gpa::pupil
