// The optimiser end to end on analytic worlds: speed keeping, slaloms (collision-free against the
// true geometry, limits within 5 %), visibility, warm-start topology, moving obstacles, honest
// statuses, and the whole objective's gradient against finite differences.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "common/finite_difference.hpp"
#include "common/scenes.hpp"
#include "planner/traj/penalties.hpp"

using namespace gpa;
using Eigen::Vector3d;
using traj::OptimizerStatus;

namespace {

// Clearance of a trajectory to vertical cylinders computed here, independently of the planner's
// distance code: horizontal distance to each axis minus its radius (the flight stays between the
// cylinders' caps), on a 5 ms grid.
double cylinderClearance(const traj::Trajectory& t, const std::vector<traj::VerticalCylinder>& cs) {
  double best = 1e9;
  for (double s = 0.0; s <= t.duration(); s += 0.005) {
    const Vector3d p = t.position(s);
    for (const auto& c : cs)
      best = std::min(best, std::hypot(p.x() - c.center.x(), p.y() - c.center.y()) - c.radius);
  }
  return best;
}

struct SpeedProfile {
  double cruise_min = 1e9, cruise_mean = 0.0, max = 0.0;
};

// Speeds on a 10 ms grid; "cruise" excludes the first and last 3 m (accelerating and braking).
SpeedProfile speedProfile(const traj::Trajectory& t, const Vector3d& start, const Vector3d& end) {
  SpeedProfile sp;
  int n = 0;
  for (double s = 0.0; s <= t.duration(); s += 0.01) {
    const double v = t.velocity(s).norm();
    sp.max = std::max(sp.max, v);
    const Vector3d p = t.position(s);
    if ((p - start).norm() > 3.0 && (p - end).norm() > 3.0) {
      sp.cruise_min = std::min(sp.cruise_min, v);
      sp.cruise_mean += v;
      ++n;
    }
  }
  sp.cruise_mean /= std::max(n, 1);
  return sp;
}

void expectEndsAtRest(const traj::Trajectory& t, const Vector3d& target) {
  const double T = t.duration();
  EXPECT_LT((t.position(T) - target).norm(), 1e-9);
  EXPECT_LT(t.velocity(T).norm(), 1e-9);
  EXPECT_LT(t.acceleration(T).norm(), 1e-9);
}

}  // namespace

class StraightCorridor : public ::testing::TestWithParam<double> {};

TEST_P(StraightCorridor, ReachesAndHoldsTheDesiredSpeed) {
  const double v = GetParam();
  const test::Scene scene = test::straightCorridor(v);
  traj::TrajectoryOptimizer optimizer;
  const auto r = optimizer.optimize(scene.bound());
  ASSERT_EQ(r.status, OptimizerStatus::kConverged) << r.message;
  const SpeedProfile sp =
      speedProfile(r.trajectory, scene.problem.start.col(0), scene.problem.target);
  EXPECT_GE(sp.cruise_min, 0.95 * v);
  EXPECT_LE(sp.max, 1.05 * v);
  EXPECT_NEAR(sp.cruise_mean, v, 0.03 * v);
  expectEndsAtRest(r.trajectory, scene.problem.target);
}

INSTANTIATE_TEST_SUITE_P(Speeds, StraightCorridor, ::testing::Values(1.0, 2.0, 3.0));

TEST(TrajectoryOptimizer, SlalomIsCollisionFreeWithinLimits) {
  const test::Scene scene = test::slalom(2.0);
  traj::TrajectoryOptimizer optimizer;
  const auto r = optimizer.optimize(scene.bound());
  ASSERT_EQ(r.status, OptimizerStatus::kConverged) << r.message;
  EXPECT_GE(cylinderClearance(r.trajectory, scene.field.cylinders),
            optimizer.config().drone_radius);
  EXPECT_TRUE(r.check.collision_free);
  EXPECT_LE(r.check.max_v, 1.05 * 2.0);
  EXPECT_LE(r.check.max_a, 1.05 * optimizer.config().limits.a);
  EXPECT_LE(r.check.max_j, 1.05 * optimizer.config().limits.j);
  // It keeps the desired speed through the clutter, not just in the open.
  const SpeedProfile sp =
      speedProfile(r.trajectory, scene.problem.start.col(0), scene.problem.target);
  EXPECT_GE(sp.cruise_mean, 0.95 * 2.0);
  expectEndsAtRest(r.trajectory, scene.problem.target);
}

class RandomSlalom : public ::testing::TestWithParam<unsigned> {};

TEST_P(RandomSlalom, IsCollisionFreeAndFast) {
  const test::Scene scene = test::randomSlalom(GetParam());
  traj::TrajectoryOptimizer optimizer;
  const auto r = optimizer.optimize(scene.bound());
  ASSERT_NE(r.status, OptimizerStatus::kInfeasible) << r.message;
  ASSERT_NE(r.status, OptimizerStatus::kInvalidInput) << r.message;
  EXPECT_GE(cylinderClearance(r.trajectory, scene.field.cylinders), 0.2);
  EXPECT_LE(r.check.max_v, 1.05 * 2.0);
  expectEndsAtRest(r.trajectory, scene.problem.target);
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomSlalom, ::testing::Values(101u, 102u, 103u, 104u));

TEST(TrajectoryOptimizer, VisibilityPenaltyImprovesTheViewAroundACorner) {
  const test::Scene scene = test::cornerWithTargetBehind();
  auto minRatio = [&](const traj::Trajectory& t) {
    // The head state is given, so the first 10 % of the flight is left out of the minimum.
    double best = 1e9;
    for (double s = 0.1 * t.duration(); s <= t.duration(); s += 0.01) {
      best = std::min(best, traj::visibilityRatio(scene.field, t.position(s), s,
                                                  *scene.problem.visibility_target, 20));
    }
    return best;
  };
  traj::OptimizerConfig without;
  without.weights.visibility = 0.0;
  const auto with_vis = traj::TrajectoryOptimizer().optimize(scene.bound());
  const auto without_vis = traj::TrajectoryOptimizer(without).optimize(scene.bound());
  ASSERT_TRUE(with_vis.check.collision_free);
  ASSERT_TRUE(without_vis.check.collision_free);
  EXPECT_GT(with_vis.cost.visibility, 0.0);
  EXPECT_GT(minRatio(with_vis.trajectory), minRatio(without_vis.trajectory) + 0.02);
}

TEST(TrajectoryOptimizer, Iros2021VisibilityFormIsSelectable) {
  const test::Scene scene = test::cornerWithTargetBehind();
  traj::OptimizerConfig iros;
  iros.visibility.form = traj::VisibilityForm::kIros2021;
  // r_k^2 - Xi^2 is in m^2 and grows with the distance to the target: scaled to the same order of
  // magnitude as the ratio form for a fair comparison, as the paper does (Sec. V-C-3).
  iros.weights.visibility = 1e-3;
  const auto a = traj::TrajectoryOptimizer().optimize(scene.bound());
  const auto b = traj::TrajectoryOptimizer(iros).optimize(scene.bound());
  ASSERT_TRUE(b.check.collision_free) << b.message;
  EXPECT_GT(b.cost.visibility, 0.0);
  EXPECT_GT((a.trajectory.position(1.5) - b.trajectory.position(1.5)).norm(), 1e-3);
}

TEST(TrajectoryOptimizer, KeepsTheWarmStartTopology) {
  // The straight line passes each cylinder on one side; the warm-start path takes the other.
  test::Scene scene = test::slalom(2.0);
  for (const auto& c : scene.field.cylinders) {
    const double side = c.center.y() > 0 ? 1.0 : -1.0;  // unnatural: beyond the cylinder
    scene.problem.path.push_back(
        Vector3d(c.center.x(), c.center.y() + side * (c.radius + 0.4), 1.0));
  }
  const auto r = traj::TrajectoryOptimizer().optimize(scene.bound());
  ASSERT_EQ(r.status, OptimizerStatus::kConverged) << r.message;
  EXPECT_GE(cylinderClearance(r.trajectory, scene.field.cylinders), 0.2);
  for (const auto& c : scene.field.cylinders) {
    // Where the trajectory crosses x = x_c it is on the warm start's side of the cylinder.
    for (double s = 0.0; s <= r.trajectory.duration(); s += 0.005) {
      const Vector3d p = r.trajectory.position(s);
      if (std::abs(p.x() - c.center.x()) < 0.02) {
        EXPECT_GT((p.y() - c.center.y()) * (c.center.y() > 0 ? 1.0 : -1.0), c.radius);
      }
    }
  }
}

TEST(TrajectoryOptimizer, AvoidsAMovingObstacleAtTheRightTime) {
  // A sphere crossing the straight path from the side; clearance is checked at absolute time.
  test::Scene scene = test::straightCorridor(2.0);
  scene.field.spheres.push_back({Vector3d(5.0, -3.0, 1.0), 0.5, Vector3d(0.0, 1.0, 0.0)});
  const auto r = traj::TrajectoryOptimizer().optimize(scene.bound());
  ASSERT_NE(r.status, OptimizerStatus::kInfeasible) << r.message;
  double best = 1e9;
  for (double s = 0.0; s <= r.trajectory.duration(); s += 0.005) {
    const Vector3d centre = Vector3d(5.0, -3.0 + s, 1.0);
    best = std::min(best, (r.trajectory.position(s) - centre).norm() - 0.5);
  }
  EXPECT_GE(best, 0.2);
}

TEST(TrajectoryOptimizer, ReportsInfeasibleWhenAWallBlocksTheWay) {
  test::Scene scene = test::straightCorridor(2.0);
  scene.field.boxes.push_back({Vector3d(8, -5, -5), Vector3d(8.5, 5, 5)});
  const auto r = traj::TrajectoryOptimizer().optimize(scene.bound());
  EXPECT_EQ(r.status, OptimizerStatus::kInfeasible);
  EXPECT_FALSE(r.check.collision_free);
  EXPECT_LT(r.check.min_clearance, 0.2);
  EXPECT_NE(r.message.find("clearance"), std::string::npos);
  EXPECT_GT(r.restarts, 0);
  // Where: the nearest approach of a fine sweep of the trajectory through the analytic field (the
  // check samples about every 2 cm of arc, so it may miss it by that much of a slope-1 field), and
  // the message names that time and place.
  double best = std::numeric_limits<double>::infinity(), best_t = 0.0;
  for (double t = 0.0; t <= r.trajectory.duration(); t += 1e-3) {
    const double d = scene.field.evaluate(r.trajectory.position(t), t).distance;
    if (d < best) best = d, best_t = t;
  }
  EXPECT_NEAR(r.check.min_clearance, best, 0.02);
  EXPECT_NEAR(r.check.min_clearance_t, best_t, 0.05);
  EXPECT_LT((r.check.min_clearance_at - r.trajectory.position(best_t)).norm(), 0.05);
  double at_t = -1.0, of_t = -1.0;
  Vector3d at;
  const std::size_t where = r.message.find(" at ");
  ASSERT_NE(where, std::string::npos) << r.message;
  ASSERT_EQ(std::sscanf(r.message.c_str() + where, " at %lf s of %lf s, (%lf, %lf, %lf)", &at_t,
                        &of_t, &at.x(), &at.y(), &at.z()),
            5)
      << r.message;
  EXPECT_NEAR(at_t, r.check.min_clearance_t, 0.006);
  EXPECT_NEAR(of_t, r.trajectory.duration(), 0.006);
  EXPECT_LT((at - r.check.min_clearance_at).norm(), 0.01);
}

TEST(TrajectoryOptimizer, NeverReportsConvergedWhenStoppedEarly) {
  traj::OptimizerConfig config;
  config.solver.max_iterations = 2;
  config.max_restarts = 0;
  const test::Scene scene = test::slalom(2.0);
  const auto r = traj::TrajectoryOptimizer(config).optimize(scene.bound());
  EXPECT_TRUE(r.status == OptimizerStatus::kMaxIterations ||
              r.status == OptimizerStatus::kInfeasible)
      << traj::toString(r.status);
  EXPECT_LE(r.iterations, 2);
}

TEST(TrajectoryOptimizer, RejectsInvalidProblemsWithAReason) {
  traj::TrajectoryOptimizer optimizer;
  test::Scene scene = test::straightCorridor(2.0);
  auto p = scene.bound();
  p.start(0, 0) = std::nan("");
  auto r = optimizer.optimize(p);
  EXPECT_EQ(r.status, OptimizerStatus::kInvalidInput);
  EXPECT_NE(r.message.find("start"), std::string::npos);
  p = scene.bound();
  p.desired_speed = 0.0;
  r = optimizer.optimize(p);
  EXPECT_EQ(r.status, OptimizerStatus::kInvalidInput);
  EXPECT_NE(r.message.find("desired_speed"), std::string::npos);
  p = scene.bound();
  p.target = p.start.col(0);
  EXPECT_EQ(optimizer.optimize(p).status, OptimizerStatus::kInvalidInput);
  p = scene.bound();
  p.path.push_back(Vector3d(1, std::numeric_limits<double>::infinity(), 1));
  r = optimizer.optimize(p);
  EXPECT_NE(r.message.find("path[0]"), std::string::npos);
}

TEST(TrajectoryOptimizer, MaxVelocityComesFromTheDesiredSpeedCappedByTheVehicle) {
  traj::TrajectoryOptimizer optimizer;  // vehicle limit 3 m/s
  test::Scene slow = test::straightCorridor(1.2);
  EXPECT_DOUBLE_EQ(optimizer.optimize(slow.bound()).limits.v, 1.2);
  test::Scene fast = test::straightCorridor(7.0);
  const auto r = optimizer.optimize(fast.bound());
  EXPECT_DOUBLE_EQ(r.limits.v, 3.0);
  EXPECT_LE(r.check.max_v, 1.05 * 3.0);
}

TEST(TrajectoryOptimizer, WholeObjectiveGradientMatchesFiniteDifferences) {
  // Everything at once through MINCO and the time map: J_e, J_t, J_d, J_c, J_vis, J_u, J_s, a
  // moving obstacle (absolute time), at the warm start and at a perturbed point.
  test::Scene scene = test::cornerWithTargetBehind();
  scene.field.spheres.push_back({Vector3d(3.0, -0.5, 1.0), 0.4, Vector3d(0.2, 0.1, 0.0)});
  const auto problem = scene.bound();
  traj::TrajectoryOptimizer optimizer;
  Eigen::VectorXd x, grad;
  ASSERT_TRUE(std::isfinite(optimizer.objective(problem, x, grad)));
  for (int trial = 0; trial < 2; ++trial) {
    if (trial == 1) x += 0.05 * Eigen::VectorXd::LinSpaced(x.size(), -1.0, 1.0);
    optimizer.objective(problem, x, grad);
    auto f = [&](const Eigen::VectorXd& y) {
      Eigen::VectorXd yy = y, g;
      return optimizer.objective(problem, yy, g);
    };
    const double scale = 1e-6 * grad.cwiseAbs().maxCoeff();
    for (int i = 0; i < x.size(); ++i) {
      const double fd = test::centralDifference(f, x, i);
      EXPECT_LT(test::relativeError(grad(i), fd, scale), 1e-6)
          << "variable " << i << " trial " << trial;
    }
  }
}
