#include "hardware/camera/frame_health.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace gpa::camera {
namespace {

std::string formatName(int channels, int bytes) {
  return std::to_string(bytes * 8) + "-bit " + std::to_string(channels) + "-channel";
}

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

const char* toString(StreamState s) {
  switch (s) {
    case StreamState::kWaiting:
      return "waiting";
    case StreamState::kOk:
      return "ok";
    case StreamState::kStalled:
      return "stalled";
    case StreamState::kBlank:
      return "blank";
    case StreamState::kFrozen:
      return "frozen";
    case StreamState::kWrongSize:
      return "wrong size";
    case StreamState::kWrongFormat:
      return "wrong format";
    case StreamState::kFailed:
      return "failed";
  }
  return "failed";
}

void FrameHealth::set(StreamState s, std::string why) {
  state_ = s;
  why_ = std::move(why);
}

void FrameHealth::failed(const std::string& why) {
  set(StreamState::kFailed, why);
  previous_.clear();
  repeats_since_ns_ = -1;
}

bool FrameHealth::check(const RawFrame& f) {
  const std::int64_t previous_ns = last_frame_ns_;
  last_frame_ns_ = f.steady_ns;
  any_frame_ = true;
  const bool format_ok = config_.depth
                             ? (f.channels == 1 && f.bytes_per_channel == 2)
                             : ((f.channels == 1 || f.channels == 3) && f.bytes_per_channel == 1);
  if (!format_ok) {
    set(StreamState::kWrongFormat,
        formatName(f.channels, f.bytes_per_channel) + " frames; " +
            (config_.depth ? "a depth stream must be 16-bit single-channel (GRAY16_LE, Z16)"
                           : "an FPV stream must be 8-bit grey or colour"));
    return false;
  }
  const std::size_t expected = static_cast<std::size_t>(f.width) *
                               static_cast<std::size_t>(f.height) *
                               static_cast<std::size_t>(f.channels * f.bytes_per_channel);
  if (f.width != config_.width || f.height != config_.height || f.data.size() != expected) {
    set(StreamState::kWrongSize, std::to_string(f.width) + " x " + std::to_string(f.height) +
                                     ", the rig says " + std::to_string(config_.width) + " x " +
                                     std::to_string(config_.height));
    return false;
  }
  // A repeat: the previous frame again, byte for byte.
  if (!previous_.empty() && previous_.size() == f.data.size() &&
      std::memcmp(previous_.data(), f.data.data(), f.data.size()) == 0) {
    if (repeats_since_ns_ < 0) repeats_since_ns_ = previous_ns;
    const double repeated = seconds(f.steady_ns - repeats_since_ns_);
    if (repeated >= config_.frozen_s) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "the same image for %.1f s", repeated);
      set(StreamState::kFrozen, buf);
    }
    return false;
  }
  repeats_since_ns_ = -1;
  previous_ = f.data;
  // Blank: one value (depth) or within blank_range counts (8-bit) over the whole image.
  int lo = 0, hi = 0;
  if (config_.depth) {
    std::uint16_t mn = 0xffff, mx = 0;
    for (std::size_t i = 0; i + 1 < f.data.size(); i += 2) {
      std::uint16_t d;
      std::memcpy(&d, f.data.data() + i, 2);
      mn = std::min(mn, d);
      mx = std::max(mx, d);
    }
    lo = mn;
    hi = mx;
    if (lo == hi) {
      set(StreamState::kBlank,
          lo == 0 ? "no depth return in any pixel"
                  : "every pixel at the same depth (" + std::to_string(lo) + " counts)");
      return false;
    }
  } else {
    const auto [mn, mx] = std::minmax_element(f.data.begin(), f.data.end());
    lo = *mn;
    hi = *mx;
    if (hi - lo <= config_.blank_range) {
      set(StreamState::kBlank, "every pixel within " + std::to_string(hi - lo) + " counts of " +
                                   std::to_string(lo) + " (a covered lens, a dark sensor?)");
      return false;
    }
  }
  set(StreamState::kOk, "");
  return true;
}

StreamState FrameHealth::state(std::int64_t now_ns) const {
  if (state_ == StreamState::kFailed) return state_;
  if (any_frame_ && seconds(now_ns - last_frame_ns_) > config_.stall_s)
    return StreamState::kStalled;
  return state_;
}

std::string FrameHealth::reason(std::int64_t now_ns) const {
  const StreamState s = state(now_ns);
  if (s == StreamState::kStalled) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "no frame for %.1f s", seconds(now_ns - last_frame_ns_));
    return buf;
  }
  if (s == StreamState::kWaiting) return "no frame yet";
  return why_;
}

}  // namespace gpa::camera
