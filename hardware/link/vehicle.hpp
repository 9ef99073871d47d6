// The vehicle as the runtime sees it (hardware/README.md, The link): its estimated state in, the
// trajectory setpoint to follow out. The simulator's quadrotor (sim::SimVehicle) implements it;
// the setpoint carries what a PX4 offboard setpoint does. Units: SI, world frame z up; attitude
// body -> world.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace gpa::link {

struct VehicleState {
  double t = 0.0;  // time the state describes, s
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body -> world
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();    // body frame, rad/s
  bool armed = true;
};

// One point of the trajectory to track, with its feed-forward terms: what the runtime streams at
// the control rate (100 Hz), and what a PX4 offboard position/velocity/acceleration/yaw setpoint
// holds.
struct TrajectorySetpoint {
  double t = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();
  double yaw = 0.0;       // rad, about world z
  double yaw_rate = 0.0;  // rad/s
};

// Empty when every number is finite (and the attitude a unit quaternion), else what is wrong.
std::string validate(const VehicleState& state);
std::string validate(const TrajectorySetpoint& setpoint);

class Vehicle {
 public:
  virtual ~Vehicle() = default;
  virtual VehicleState state() const = 0;
  // The setpoint to track from this call on (held until the next one).
  virtual void command(const TrajectorySetpoint& setpoint) = 0;
};

}  // namespace gpa::link
