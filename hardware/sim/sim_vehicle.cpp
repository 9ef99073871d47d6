#include "hardware/sim/sim_vehicle.hpp"

#include <cmath>
#include <stdexcept>

namespace gpa::sim {

SimVehicle::SimVehicle(const QuadrotorParams& params, const So3ControllerConfig& control,
                       const SimVehicleConfig& config)
    : config_(config), quad_(params), controller_(params, control) {
  if (!(config.physics_dt > 0.0 && std::isfinite(config.physics_dt)))
    throw std::invalid_argument("physics_dt: must be positive");
  if (config.position_every < 1) throw std::invalid_argument("position_every: must be at least 1");
  reset(Eigen::Vector3d::Zero(), 0.0);
}

void SimVehicle::reset(const Eigen::Vector3d& position, double yaw, double t) {
  quad_.reset(position, yaw);
  time_ = t;
  steps_ = 0;
  setpoint_ = {};
  setpoint_.t = t;
  setpoint_.position = position;
  setpoint_.yaw = yaw;
  controller_.updatePosition(setpoint_, state());
}

link::VehicleState SimVehicle::state() const {
  link::VehicleState s = quad_.vehicleState();
  s.t = time_;
  return s;
}

void SimVehicle::command(const link::TrajectorySetpoint& setpoint) {
  if (const std::string e = link::validate(setpoint); !e.empty())
    throw std::invalid_argument("setpoint." + e);
  setpoint_ = setpoint;
}

void SimVehicle::advanceTo(double t) {
  while (time_ + 0.5 * config_.physics_dt <= t) {
    if (steps_ % config_.position_every == 0) controller_.updatePosition(setpoint_, state());
    const QuadrotorState& s = quad_.state();
    quad_.step(config_.physics_dt, controller_.attitudeRpm(s.attitude, s.angular_velocity));
    ++steps_;
    time_ += config_.physics_dt;
  }
}

}  // namespace gpa::sim
