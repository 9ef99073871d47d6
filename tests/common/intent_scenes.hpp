// Known geometry for the intent tests and BM_TopologicalPath: a drone at (0, 0, 1) looking along
// +x over a floor (the box z in [-1, 0]), with
//   twoPillars: vertical cylinders of radius 0.25 at (3, +-0.6), 0 to 3 m tall (a 0.7 m gap);
//   ring: a free-floating square frame at x = 3, centred at (3, 0, 1.2), a 1 m x 1 m hole framed
//     by bars 0.15 m thick (optionally a wall behind it at x = 4);
// plus the gaze pixel of a world point, and seeded depth corruption (holes, noise, speckle).
#pragma once

#include <Eigen/Core>
#include <random>

#include "common/depth_raycast.hpp"
#include "common/poses.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/traj/analytic_obstacles.hpp"

namespace gpa::test {

inline const Eigen::Vector3d kDronePosition(0.0, 0.0, 1.0);
inline constexpr double kPillarRadius = 0.25;
inline const Eigen::Vector2d kLeftPillar(3.0, 0.6), kRightPillar(3.0, -0.6);  // body y points left
inline const Eigen::Vector3d kRingCenter(3.0, 0.0, 1.2);
inline constexpr double kRingHole = 1.0, kRingBar = 0.15;

inline void addFloor(traj::AnalyticDistanceField& w) {
  w.boxes.push_back({Eigen::Vector3d(-20, -20, -1), Eigen::Vector3d(20, 20, 0)});
}

inline traj::AnalyticDistanceField twoPillars() {
  traj::AnalyticDistanceField w;
  addFloor(w);
  w.cylinders.push_back({kLeftPillar, kPillarRadius, 0.0, 3.0});
  w.cylinders.push_back({kRightPillar, kPillarRadius, 0.0, 3.0});
  return w;
}

inline traj::AnalyticDistanceField ring(bool wall_behind = false) {
  traj::AnalyticDistanceField w;
  addFloor(w);
  const double h = 0.5 * kRingHole, b = kRingBar, x0 = kRingCenter.x() - 0.05,
               x1 = kRingCenter.x() + 0.05;
  const double y = kRingCenter.y(), z = kRingCenter.z();
  w.boxes.push_back(
      {Eigen::Vector3d(x0, y - h - b, z + h), Eigen::Vector3d(x1, y + h + b, z + h + b)});  // top
  w.boxes.push_back({Eigen::Vector3d(x0, y - h - b, z - h - b),
                     Eigen::Vector3d(x1, y + h + b, z - h)});  // bottom
  w.boxes.push_back(
      {Eigen::Vector3d(x0, y + h, z - h), Eigen::Vector3d(x1, y + h + b, z + h)});  // left
  w.boxes.push_back(
      {Eigen::Vector3d(x0, y - h - b, z - h), Eigen::Vector3d(x1, y - h, z + h)});  // right
  if (wall_behind) w.boxes.push_back({Eigen::Vector3d(4.0, -10, 0), Eigen::Vector3d(4.3, 10, 4)});
  return w;
}

inline traj::AnalyticDistanceField emptyScene() {
  traj::AnalyticDistanceField w;
  addFloor(w);
  return w;
}

// The pixel at which `camera` at `pose` sees world point p (p must lie in front of it).
inline Eigen::Vector2d pixelOf(const Eigen::Vector3d& p, const geometry::CameraModel& camera,
                               const geometry::Pose& pose) {
  Eigen::Vector2d px;
  (void)camera.project((pose.worldFromBody() * camera.body_from_camera).inverse() * p, px);
  return px;
}

// Depth as a real sensor gives it: a fraction of pixels without return, Gaussian noise growing
// with the square of depth (sigma at 1 m), and spurious returns at random depths in [0.3, 4.5] m.
inline void corruptDepth(geometry::DepthImage& d, unsigned seed, double hole_fraction,
                         double sigma_1m, double speckle_fraction) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), range(0.3, 4.5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (float& z : d.depth) {
    const double r = unit(rng);
    if (r < hole_fraction) {
      z = 0.0f;
    } else if (r < hole_fraction + speckle_fraction) {
      z = static_cast<float>(range(rng));
    } else if (z > 0.0f) {
      z = static_cast<float>(z + sigma_1m * z * z * noise(rng));
    }
  }
}

}  // namespace gpa::test
