#include "server/onboard/session/pilot_inputs.hpp"

#include <utility>

namespace gpa::session {

PilotInputs::PilotInputs(const geometry::CameraModel& fpv)
    : width_(fpv.intrinsics.width), height_(fpv.intrinsics.height) {}

void PilotInputs::pushGaze(double u, double v, double confidence, double now) {
  intent::GazeSample s;
  s.t = now;
  s.pixel = Eigen::Vector2d(u * width_ - 0.5, v * height_ - 0.5);  // normalised -> pixel centres
  s.confidence = confidence;
  std::lock_guard lock(mutex_);
  if (gaze_.size() >= 512)
    gaze_.pop_front();  // bounded: about 4 s of a 120 Hz tracker between polls
  gaze_.push_back(s);
  last_gaze_ = s;
  recent_.emplace_back(s.t, s.confidence);
  while (recent_.size() > 1024 || recent_.front().first < s.t - 1.0) recent_.pop_front();
}

PilotInputs::GazeActivity PilotInputs::activity(double now) const {
  std::lock_guard lock(mutex_);
  GazeActivity a;
  int n = 0;
  double confidence = 0.0;
  for (const auto& [t, c] : recent_) {
    if (t <= now - 1.0 || t > now) continue;
    ++n;
    confidence += c;
  }
  a.rate_hz = n;
  if (n > 0) a.confidence = confidence / n;
  return a;
}

void PilotInputs::pushThrottle(double value, double now) {
  std::lock_guard lock(mutex_);
  throttle_ = link::ThrottleSample{now, value};
}

void PilotInputs::pushSticks(const intent::RcSticks& sticks) {
  std::lock_guard lock(mutex_);
  sticks_ = sticks;
}

std::vector<intent::GazeSample> PilotInputs::poll(double /*now*/) {
  std::lock_guard lock(mutex_);
  std::vector<intent::GazeSample> out(gaze_.begin(), gaze_.end());
  gaze_.clear();
  return out;
}

std::optional<intent::RcSticks> PilotInputs::pollSticks() {
  std::lock_guard lock(mutex_);
  return std::exchange(sticks_, std::nullopt);
}

std::optional<link::ThrottleSample> PilotInputs::pollThrottle() {
  std::lock_guard lock(mutex_);
  return std::exchange(throttle_, std::nullopt);
}

std::optional<intent::GazeSample> PilotInputs::lastGaze() const {
  std::lock_guard lock(mutex_);
  return last_gaze_;
}

}  // namespace gpa::session
