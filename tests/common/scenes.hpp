// The optimiser's test scenes, shared by the unit tests and gpa-bench: analytic worlds with known
// geometry (straight corridor, slalom, corner with a visibility target, seeded random slaloms).
#pragma once

#include <memory>
#include <random>

#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/trajectory_optimizer.hpp"

namespace gpa::test {

struct Scene {
  traj::AnalyticDistanceField field;
  traj::OptimizationProblem problem;
  // The problem with its field pointer set (scenes are returned by value).
  traj::OptimizationProblem bound() const {
    traj::OptimizationProblem p = problem;
    p.field = &field;
    return p;
  }
};

inline traj::BoundaryState restAt(const Eigen::Vector3d& p) {
  traj::BoundaryState s = traj::BoundaryState::Zero();
  s.col(0) = p;
  return s;
}

// A 20 m corridor, 3 m wide, walls as boxes; fly its length at `speed`.
inline Scene straightCorridor(double speed = 2.0) {
  Scene s;
  s.field.boxes.push_back({Eigen::Vector3d(-1, 1.5, 0), Eigen::Vector3d(21, 2.0, 3)});
  s.field.boxes.push_back({Eigen::Vector3d(-1, -2.0, 0), Eigen::Vector3d(21, -1.5, 3)});
  s.problem.start = restAt({0, 0, 1});
  s.problem.target = {20, 0, 1};
  s.problem.desired_speed = speed;
  return s;
}

// Cylinders r = 0.4 every 3 m, offset +-0.3 m from the straight line, which passes through each.
inline Scene slalom(double speed = 2.0) {
  Scene s;
  for (int k = 0; k < 4; ++k) {
    const double y = (k % 2 == 0) ? 0.3 : -0.3;
    s.field.cylinders.push_back({Eigen::Vector2d(3.0 * (k + 1), y), 0.4, 0.0, 3.0});
  }
  s.problem.start = restAt({0, 0, 1});
  s.problem.target = {15, 0, 1};
  s.problem.desired_speed = speed;
  return s;
}

// A seeded random slalom: n cylinders along x with random spacing, offsets and radii.
inline Scene randomSlalom(unsigned seed, int n = 4, double speed = 2.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> gap(2.5, 3.5), offset(0.0, 0.35), radius(0.3, 0.5);
  Scene s;
  double x = 0.0;
  for (int k = 0; k < n; ++k) {
    x += gap(rng);
    const double side = (k % 2 == 0) ? 1.0 : -1.0;
    s.field.cylinders.push_back({Eigen::Vector2d(x, side * offset(rng)), radius(rng), 0.0, 3.0});
  }
  s.problem.start = restAt({0, 0, 1});
  s.problem.target = {x + 3.0, 0, 1};
  s.problem.desired_speed = speed;
  return s;
}

// A corner: a block north-east of the start; the target and visibility target lie behind its
// south-east corner, hidden from the start.
inline Scene cornerWithTargetBehind(double speed = 2.0) {
  Scene s;
  s.field.boxes.push_back({Eigen::Vector3d(2, 1, 0), Eigen::Vector3d(6, 5, 3)});
  s.problem.start = restAt({0, 0, 1});
  s.problem.target = {7.5, 3.5, 1};
  s.problem.path = {Eigen::Vector3d(6.5, 0.3, 1)};  // around the corner
  s.problem.visibility_target = s.problem.target;
  s.problem.desired_speed = speed;
  return s;
}

}  // namespace gpa::test
