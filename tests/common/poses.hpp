// Body poses for tests: a position and a yaw about world z (level flight).
#pragma once

#include <Eigen/Geometry>

#include "planner/geometry/camera.hpp"

namespace gpa::test {

inline geometry::Pose poseAt(const Eigen::Vector3d& p, double yaw = 0.0) {
  geometry::Pose pose;
  pose.position = p;
  pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  return pose;
}

}  // namespace gpa::test
