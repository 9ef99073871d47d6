#include "planner/intent/rc_intent.hpp"

#include <cmath>
#include <stdexcept>

namespace gpa::intent {

std::string validate(const ThrottleConfig& c) {
  if (!(std::isfinite(c.max_speed) && c.max_speed > 0.0)) return "max_speed: must be positive";
  if (!(c.deadzone >= 0.0 && c.deadzone < 1.0)) return "deadzone: must lie in [0, 1)";
  return {};
}

double desiredSpeed(double throttle, const ThrottleConfig& c) {
  if (!(throttle >= 0.0 && throttle <= 1.0)) {
    throw std::invalid_argument("throttle: expected a number in [0, 1], got " +
                                std::to_string(throttle));
  }
  if (throttle < c.deadzone) return 0.0;
  return c.max_speed * (throttle - c.deadzone) / (1.0 - c.deadzone);
}

std::string validate(const RcIntentConfig& c) {
  if (!(c.deadzone >= 0.0 && c.deadzone < 1.0)) return "deadzone: must lie in [0, 1)";
  if (!(c.frame_hold >= 0.0 && c.frame_hold <= 2.0)) return "frame_hold: must lie in [0, 2]";
  return {};
}

double headingOf(const geometry::Pose& pose) {
  Eigen::Vector3d forward = pose.orientation * Eigen::Vector3d::UnitX();
  if (std::hypot(forward.x(), forward.y()) < 1e-6)
    forward = pose.orientation * Eigen::Vector3d::UnitZ();  // pointing straight up or down
  return std::atan2(forward.y(), forward.x());
}

std::optional<Eigen::Vector3d> rcDirection(const RcSticks& s, const geometry::Pose& pose,
                                           const RcIntentConfig& c) {
  return rcDirection(s, headingOf(pose), c);
}

std::optional<Eigen::Vector3d> rcDirection(const RcSticks& s, double heading,
                                           const RcIntentConfig& c) {
  auto check = [](double x, const char* name) {
    if (!(x >= -1.0 && x <= 1.0)) {
      throw std::invalid_argument(std::string(name) + ": expected a deflection in [-1, 1], got " +
                                  std::to_string(x));
    }
  };
  check(s.roll, "roll");
  check(s.pitch, "pitch");
  check(s.climb, "climb");
  const Eigen::Vector3d sticks(s.pitch, s.roll, s.climb);
  if (!std::isfinite(heading)) throw std::invalid_argument("heading: not finite");
  if (sticks.norm() <= c.deadzone) return std::nullopt;
  const Eigen::Vector3d forward(std::cos(heading), std::sin(heading), 0.0);
  const Eigen::Vector3d right(forward.y(), -forward.x(), 0.0);  // heading rotated -90 deg about z
  return (s.pitch * forward + s.roll * right + s.climb * Eigen::Vector3d::UnitZ()).normalized();
}

RcFrameHold::RcFrameHold(const RcIntentConfig& config) : config_(config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("rc intent config: " + e);
}

double RcFrameHold::update(const RcSticks& s, double heading) {
  const Eigen::Vector3d deflection(s.roll, s.pitch, s.climb);
  if (deflection.norm() <= config_.deadzone) {
    command_.reset();
    return heading;
  }
  if (!command_ || (deflection - command_->deflection).norm() >= config_.frame_hold)
    command_ = Command{deflection, heading};
  return command_->heading;
}

}  // namespace gpa::intent
