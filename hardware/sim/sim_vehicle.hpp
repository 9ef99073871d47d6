// The simulated vehicle behind link::Vehicle: the quadrotor and its SO(3) controller, stepped on
// the simulation clock. The physics runs at 1 kHz with the attitude loop; the position loop runs
// at 100 Hz, as on a flight controller that takes position/velocity/acceleration setpoints.
#pragma once

#include "hardware/link/vehicle.hpp"
#include "hardware/sim/quadrotor.hpp"
#include "hardware/sim/so3_controller.hpp"

namespace gpa::sim {

struct SimVehicleConfig {
  double physics_dt = 0.001;  // s, one RK4 step and one attitude-loop update
  int position_every = 10;    // physics steps per position-loop update (100 Hz)
};

class SimVehicle final : public link::Vehicle {
 public:
  explicit SimVehicle(const QuadrotorParams& params = {}, const So3ControllerConfig& control = {},
                      const SimVehicleConfig& config = {});

  // Hovering at `position` facing `yaw`, holding there, at time t.
  void reset(const Eigen::Vector3d& position, double yaw, double t = 0.0);
  link::VehicleState state() const override;
  // Throws std::invalid_argument naming the field of a non-finite setpoint (the last good one
  // stays in force).
  void command(const link::TrajectorySetpoint& setpoint) override;
  // Runs the simulation forward to time t (whole physics steps; no-op for an earlier t).
  void advanceTo(double t);

  double time() const { return time_; }
  const Quadrotor& quadrotor() const { return quad_; }
  const link::TrajectorySetpoint& setpoint() const { return setpoint_; }

 private:
  SimVehicleConfig config_;
  Quadrotor quad_;
  So3Controller controller_;
  link::TrajectorySetpoint setpoint_;
  double time_ = 0.0;
  long steps_ = 0;
};

}  // namespace gpa::sim
