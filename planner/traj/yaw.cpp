#include "planner/traj/yaw.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace gpa::traj {

std::string validate(const YawConfig& c) {
  if (!(std::isfinite(c.max_rate) && c.max_rate > 0.0)) return "max_rate: must be positive";
  if (!(std::isfinite(c.max_accel) && c.max_accel > 0.0)) return "max_accel: must be positive";
  if (!(std::isfinite(c.min_distance) && c.min_distance >= 0.0))
    return "min_distance: must not be negative";
  return {};
}

double angleDifference(double a, double b) {
  double d = std::remainder(a - b, 2.0 * std::numbers::pi);
  if (d <= -std::numbers::pi) d += 2.0 * std::numbers::pi;
  return d;
}

double topologyYaw(const Eigen::Vector3d& p, const Eigen::Vector3d& focus, double hold,
                   const YawConfig& c) {
  const Eigen::Vector2d d = (focus - p).head<2>();
  if (!(d.norm() > c.min_distance)) return hold;
  return std::atan2(d.y(), d.x());
}

double YawTracker::step(double dt, double desired) {
  if (!(dt > 0.0) || !std::isfinite(desired)) return yaw_;
  const double error = angleDifference(desired, yaw_);
  // The rate from which braking at max_accel ends exactly at the desired yaw, capped at max_rate.
  const double brake_rate = std::sqrt(2.0 * config_.max_accel * std::abs(error));
  const double wanted = std::copysign(std::min(config_.max_rate, brake_rate), error);
  const double dv = std::clamp(wanted - rate_, -config_.max_accel * dt, config_.max_accel * dt);
  rate_ += dv;
  // Do not overshoot within one step.
  double move = rate_ * dt;
  if (std::abs(move) > std::abs(error) && move * error > 0.0) {
    move = error;
    rate_ = std::abs(error) < 1e-12 ? 0.0 : rate_;
  }
  yaw_ = angleDifference(yaw_ + move, 0.0);
  return yaw_;
}

}  // namespace gpa::traj
