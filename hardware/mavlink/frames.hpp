// The flight controller's frames and the project's (hardware/README.md, MAVLink): PX4 and
// ArduPilot report and take positions in local NED (x north, y east, z down, from the EKF's
// origin) and attitudes as body FRD (x forward, y right, z down) -> NED; the project's world is z
// up and its body x forward, y left, z up (FLU). A FrameConvention places the NED origin in the
// world and says where north points: world = origin + R_wn ned, with R_wn's columns north, east
// and down in world coordinates,
//   north = (cos n, sin n, 0), east = (sin n, -cos n, 0), down = (0, 0, -1),  n = north_yaw,
// so the default n = pi/2 is ENU (world x east, y north), the convention of ROS and MAVROS. A
// vector in FLU is one in FRD with y and z negated; attitudes: R_wb = R_wn R_nf diag(1, -1, -1).
// Yaw: a world yaw psi (about z up, from world x) is the heading h = n - psi (about down, from
// north), and yaw rates change sign.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <numbers>

#include "hardware/link/vehicle.hpp"
#include "hardware/mavlink/messages.hpp"

namespace gpa::mavlink {

struct FrameConvention {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world position of the NED origin, m
  double north_yaw = std::numbers::pi / 2;           // world yaw of north, rad (pi/2: ENU)
  Eigen::Matrix3d worldFromNed() const;              // R_wn
};

Eigen::Vector3d nedToWorldPoint(const FrameConvention& c, const Eigen::Vector3d& ned);
Eigen::Vector3d worldToNedPoint(const FrameConvention& c, const Eigen::Vector3d& world);
Eigen::Vector3d nedToWorldVector(const FrameConvention& c, const Eigen::Vector3d& ned);
Eigen::Vector3d worldToNedVector(const FrameConvention& c, const Eigen::Vector3d& world);
// Body FRD <-> FLU vectors (angular rates, body velocities): y and z negated (its own inverse).
Eigen::Vector3d frdToFlu(const Eigen::Vector3d& v);
// Attitudes: q_nf (FRD -> NED) <-> q_wb (FLU -> world).
Eigen::Quaterniond nedFrdToWorldFlu(const FrameConvention& c, const Eigen::Quaterniond& q_nf);
Eigen::Quaterniond worldFluToNedFrd(const FrameConvention& c, const Eigen::Quaterniond& q_wb);
double worldYawToHeading(const FrameConvention& c, double yaw);  // wrapped to (-pi, pi]
double headingToWorldYaw(const FrameConvention& c, double heading);

// SET_POSITION_TARGET_LOCAL_NED's type_mask bits (set: ignore that field).
namespace type_mask {
inline constexpr std::uint16_t kX = 1, kY = 2, kZ = 4, kVx = 8, kVy = 16, kVz = 32, kAx = 64,
                               kAy = 128, kAz = 256, kForce = 512, kYaw = 1024, kYawRate = 2048;
// Position, velocity, acceleration and yaw, as a trajectory tracker sends them (MAVSDK's
// position-velocity-acceleration setpoint): the yaw rate ignored.
inline constexpr std::uint16_t kPositionVelocityAccelerationYaw = kYawRate;
}  // namespace type_mask

// The setpoint of a trajectory point in local NED (position, velocity, acceleration and yaw), for
// MAV_FRAME_LOCAL_NED; time_boot_ms and the target ids are the caller's.
SetPositionTargetLocalNed toSetpointMessage(const FrameConvention& c,
                                            const link::TrajectorySetpoint& s);
// And back: what a received SET_POSITION_TARGET_LOCAL_NED asks for in the world (the fields its
// mask ignores left at zero, yaw at 0 when ignored). Used by the simulator-autopilot.
link::TrajectorySetpoint fromSetpointMessage(const FrameConvention& c,
                                             const SetPositionTargetLocalNed& m);

}  // namespace gpa::mavlink
