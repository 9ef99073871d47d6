// The simulated vehicle behind link::Vehicle: it holds its start pose, flies to a commanded
// setpoint on the simulation clock, and refuses a malformed setpoint without letting go of the
// last good one.
#include <gtest/gtest.h>

#include <cmath>

#include "hardware/sim/sim_vehicle.hpp"

namespace gpa::sim {
namespace {

TEST(SimVehicle, HoldsItsStartPose) {
  SimVehicle v;
  v.reset({1.0, 2.0, 1.5}, 0.4, 10.0);
  v.advanceTo(15.0);
  EXPECT_NEAR(v.time(), 15.0, 1e-9);
  const link::VehicleState s = v.state();
  EXPECT_LT((s.position - Eigen::Vector3d(1.0, 2.0, 1.5)).norm(), 1e-6);
  EXPECT_NEAR(s.t, 15.0, 1e-9);
  const double yaw =
      std::atan2(2.0 * (s.attitude.w() * s.attitude.z() + s.attitude.x() * s.attitude.y()),
                 1.0 - 2.0 * (s.attitude.y() * s.attitude.y() + s.attitude.z() * s.attitude.z()));
  EXPECT_NEAR(yaw, 0.4, 1e-6);
}

TEST(SimVehicle, FliesToACommandedSetpoint) {
  SimVehicle v;
  v.reset({0.0, 0.0, 1.0}, 0.0);
  link::TrajectorySetpoint sp;
  sp.position = {1.0, -0.5, 1.5};
  sp.yaw = 0.5;
  v.command(sp);
  v.advanceTo(6.0);
  EXPECT_LT((v.state().position - sp.position).norm(), 0.01);
  EXPECT_LT(v.state().velocity.norm(), 0.01);
  EXPECT_FALSE(v.quadrotor().floorContact());
}

TEST(SimVehicle, RefusesAMalformedSetpointAndKeepsTheLastGoodOne) {
  SimVehicle v;
  v.reset({0.0, 0.0, 1.0}, 0.0);
  link::TrajectorySetpoint sp;
  sp.position = {0.5, 0.0, 1.0};
  v.command(sp);
  link::TrajectorySetpoint bad = sp;
  bad.velocity.x() = std::nan("");
  try {
    v.command(bad);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "setpoint.velocity: not finite");
  }
  EXPECT_EQ(v.setpoint().position, sp.position);
  v.advanceTo(5.0);
  EXPECT_LT((v.state().position - sp.position).norm(), 0.01);
}

}  // namespace
}  // namespace gpa::sim
