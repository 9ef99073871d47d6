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
  return {};
}

std::optional<Eigen::Vector3d> rcDirection(const RcSticks& s, const geometry::Pose& pose,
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
  if (sticks.norm() <= c.deadzone) return std::nullopt;
  Eigen::Vector3d forward = pose.orientation * Eigen::Vector3d::UnitX();
  forward.z() = 0.0;
  if (forward.norm() < 1e-6)
    forward = pose.orientation * Eigen::Vector3d::UnitZ();  // pointing straight up or down
  forward.z() = 0.0;
  forward.normalize();
  const Eigen::Vector3d right(forward.y(), -forward.x(), 0.0);  // heading rotated -90 deg about z
  return (s.pitch * forward + s.roll * right + s.climb * Eigen::Vector3d::UnitZ()).normalized();
}

}  // namespace gpa::intent
