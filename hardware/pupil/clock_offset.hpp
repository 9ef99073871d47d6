// The offset from our clock to a device's clock, from request/response round trips (Cristian's
// method): a round sent at local time t0 and answered at t1 with the device's time d says that
// d was read at about (t0 + t1) / 2, so offset = d - (t0 + t1) / 2, uncertain by at most half
// the round trip. Of the last `window` rounds the one with the shortest round trip is trusted
// (the least queueing); a window, not all rounds ever, so that a device clock that is set anew
// (Pupil Remote's `T`) is followed within `window` rounds.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>

namespace gpa::pupil {

struct ClockRound {
  double sent = 0.0, received = 0.0;  // our clock, s
  double device = 0.0;                // the device's time in the answer, s
  double roundTrip() const { return received - sent; }
  double offset() const { return device - 0.5 * (sent + received); }
};

class ClockOffset {
 public:
  explicit ClockOffset(std::size_t window = 16);

  // Adds one round; false (and ignored) when it is not finite or ran backwards.
  bool add(const ClockRound& round);
  // The shortest round trip's offset among the window (device time - our time), none before the
  // first round.
  std::optional<double> offset() const;
  std::optional<double> roundTrip() const;  // ... and its round trip, s
  // A device time on our clock (requires offset()).
  double toLocal(double device_time) const { return device_time - *offset(); }
  std::size_t rounds() const { return rounds_.size(); }
  void clear() { rounds_.clear(); }

 private:
  const ClockRound* best() const;
  std::size_t window_;
  std::deque<ClockRound> rounds_;
};

}  // namespace gpa::pupil
