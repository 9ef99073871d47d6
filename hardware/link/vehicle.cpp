#include "hardware/link/vehicle.hpp"

#include <cmath>

namespace gpa::link {

std::string validate(const VehicleState& s) {
  if (!std::isfinite(s.t)) return "t: not a finite number";
  if (!s.position.allFinite()) return "position: not finite";
  if (!s.velocity.allFinite()) return "velocity: not finite";
  if (!s.acceleration.allFinite()) return "acceleration: not finite";
  if (!s.attitude.coeffs().allFinite() || std::abs(s.attitude.norm() - 1.0) > 1e-6)
    return "attitude: not a unit quaternion";
  if (!s.angular_velocity.allFinite()) return "angular_velocity: not finite";
  return {};
}

std::string validate(const TrajectorySetpoint& s) {
  if (!std::isfinite(s.t)) return "t: not a finite number";
  if (!s.position.allFinite()) return "position: not finite";
  if (!s.velocity.allFinite()) return "velocity: not finite";
  if (!s.acceleration.allFinite()) return "acceleration: not finite";
  if (!s.jerk.allFinite()) return "jerk: not finite";
  if (!std::isfinite(s.yaw) || !std::isfinite(s.yaw_rate)) return "yaw: not finite";
  return {};
}

}  // namespace gpa::link
