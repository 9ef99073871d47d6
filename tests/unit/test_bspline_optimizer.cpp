// EGO-Planner's B-spline optimiser as the baseline flies it: a straight hop in free space at the
// desired speed, a sphere on the way avoided with the post-check's clearance, time lengthened
// (never shortened) when the limits are exceeded, and invalid problems refused.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/bspline_optimizer.hpp"

namespace gpa::traj {
namespace {

OptimizationProblem hop(double length, double speed) {
  OptimizationProblem p;
  p.start = BoundaryState::Zero();
  p.start.col(0) = Eigen::Vector3d(0, 0, 1);
  p.target = Eigen::Vector3d(length, 0, 1);
  p.desired_speed = speed;
  return p;
}

TEST(BsplineOptimizer, FliesAStraightHopAtAboutTheDesiredSpeed) {
  const OptimizationProblem p = hop(8.0, 1.5);
  const OptimizationResult r = BsplineOptimizer().optimize(p);
  ASSERT_TRUE(r.status == OptimizerStatus::kConverged ||
              r.status == OptimizerStatus::kMaxIterations)
      << r.message;
  const Trajectory& t = r.trajectory;
  EXPECT_LT((t.piece(t.pieceCount() - 1).position(t.piece(t.pieceCount() - 1).duration) - p.target)
                .norm(),
            0.05);
  EXPECT_LT(t.piece(0).position(0.0).x(), 1e-6 + 0.05);
  // Halfway: the knots are spaced for the desired speed, but the start and the end are at rest
  // and the knot count fixes the duration, so the middle runs faster, held by the per-axis limit
  // (1.2 x 1.5 m/s, 5 % tolerated before the time is lengthened): EGO-Planner's speed is set by
  // its knots, not by a speed term.
  const auto [i, local] = t.locate(0.5 * t.duration());
  const double v = t.piece(i).velocity(local).norm();
  EXPECT_GT(v, 1.5);
  EXPECT_LT(v, 1.8 * 1.05);
  EXPECT_TRUE(r.check.collision_free);
  EXPECT_TRUE(r.check.within_limits);
}

TEST(BsplineOptimizer, KeepsItsClearanceFromASphereOnTheWay) {
  OptimizationProblem p = hop(8.0, 1.5);
  AnalyticDistanceField field;
  field.spheres.push_back({Eigen::Vector3d(4.0, 0.1, 1.0), 0.5, Eigen::Vector3d::Zero()});
  p.field = &field;
  const OptimizationResult r = BsplineOptimizer().optimize(p);
  ASSERT_NE(r.status, OptimizerStatus::kInvalidInput) << r.message;
  EXPECT_TRUE(r.check.collision_free) << r.message << " clearance " << r.check.min_clearance;
  EXPECT_GE(r.check.min_clearance, 0.2);
  // It went round: the straight line would pass 0.1 m from the centre.
  double farthest = 0.0;
  for (int k = 0; k <= 400; ++k) {
    const auto [i, local] = r.trajectory.locate(r.trajectory.duration() * k / 400.0);
    farthest = std::max(farthest, std::abs(r.trajectory.piece(i).position(local).y()));
  }
  EXPECT_GT(farthest, 0.5);
}

TEST(BsplineOptimizer, LengthensTheTimeWhenTheLimitsAreExceeded) {
  BsplineOptimizerConfig config;
  config.cost.max_a = 1.0;  // too little for the knot span's start from rest
  const OptimizationProblem p = hop(6.0, 2.0);
  const OptimizationResult lengthened = BsplineOptimizer(config).optimize(p);
  const OptimizationResult plain = BsplineOptimizer().optimize(p);
  EXPECT_EQ(lengthened.restarts, 1);
  EXPECT_GT(lengthened.trajectory.duration(), plain.trajectory.duration());
  // Never shortened: the same knot count, each span longer.
  EXPECT_EQ(lengthened.trajectory.pieceCount(), plain.trajectory.pieceCount());
}

TEST(BsplineOptimizer, RefusesAnInvalidProblem) {
  OptimizationProblem p = hop(5.0, 0.0);
  EXPECT_EQ(BsplineOptimizer().optimize(p).status, OptimizerStatus::kInvalidInput);
  p = hop(0.0, 1.0);
  const OptimizationResult r = BsplineOptimizer().optimize(p);
  EXPECT_EQ(r.status, OptimizerStatus::kInvalidInput);
  EXPECT_EQ(r.message, "the target is where the drone is");
}

}  // namespace
}  // namespace gpa::traj
