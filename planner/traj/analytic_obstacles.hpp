// Exact signed distance fields of simple shapes, and their union: the obstacles of hand-written
// planning problems and the analytic ground truth of the optimiser's tests.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/traj/distance_field.hpp"

namespace gpa::traj {

// Sphere, optionally moving with constant velocity: centre(t) = center + velocity * t.
struct Sphere {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
};

// Vertical cylinder (axis along world z) with flat caps at z_min and z_max.
struct VerticalCylinder {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
  double z_min = 0.0;
  double z_max = 0.0;
};

// Axis-aligned box.
struct Box {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

DistanceSample signedDistance(const Sphere& s, const Eigen::Vector3d& p, double t);
DistanceSample signedDistance(const VerticalCylinder& c, const Eigen::Vector3d& p);
DistanceSample signedDistance(const Box& b, const Eigen::Vector3d& p);

// The union of the shapes: the distance and gradient of the nearest one (exact outside all
// shapes). With no shapes the distance is kFreeSpaceDistance with a zero gradient.
class AnalyticDistanceField final : public DistanceField {
 public:
  static constexpr double kEmptyDistance = kFreeSpaceDistance;

  std::vector<Sphere> spheres;
  std::vector<VerticalCylinder> cylinders;
  std::vector<Box> boxes;

  DistanceSample evaluate(const Eigen::Vector3d& p, double t) const override;
  bool timeVarying() const override;
  bool empty() const { return spheres.empty() && cylinders.empty() && boxes.empty(); }
};

}  // namespace gpa::traj
