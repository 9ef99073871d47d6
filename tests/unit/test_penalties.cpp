// Every penalty's analytic gradient, pushed through the constraint points onto the coefficients
// c and the durations T, against central differences (1e-6 relative); plus analytic values.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "common/finite_difference.hpp"
#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/penalties.hpp"

using namespace gpa::traj;
using Eigen::Vector3d;

namespace {

constexpr int kPieces = 3;
constexpr int kKappa = 8;

using SampledPenalty = std::function<double(ConstraintPoints&)>;

// K(c, T) for x = [vec(c) (column-major, 6M x 3), T].
double evaluate(const SampledPenalty& penalty, const Eigen::VectorXd& x, Eigen::VectorXd* grad) {
  const int M = kPieces;
  Eigen::MatrixX3d c = Eigen::Map<const Eigen::MatrixX3d>(x.data(), 6 * M, 3);
  Eigen::VectorXd T = x.tail(M);
  ConstraintPoints points;
  points.sample(c, T, kKappa);
  const double cost = penalty(points);
  if (grad) {
    Eigen::MatrixX3d gc = Eigen::MatrixX3d::Zero(6 * M, 3);
    Eigen::VectorXd gT = Eigen::VectorXd::Zero(M);
    points.propagate(gc, gT);
    grad->resize(x.size());
    grad->head(18 * M) = Eigen::Map<const Eigen::VectorXd>(gc.data(), 18 * M);
    grad->tail(M) = gT;
  }
  return cost;
}

Eigen::VectorXd randomTrajectory(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), dur(0.6, 1.4);
  Eigen::VectorXd x(19 * kPieces);
  Eigen::MatrixX3d c(6 * kPieces, 3);
  for (int i = 0; i < kPieces; ++i) {
    for (int r = 0; r < 6; ++r) {
      const double scale = r < 2 ? 1.5 : 1.0 / (r * r);
      for (int a = 0; a < 3; ++a) c(6 * i + r, a) = scale * u(rng) + (r == 0 ? 1.5 * i : 0.0);
    }
  }
  x.head(18 * kPieces) = Eigen::Map<const Eigen::VectorXd>(c.data(), 18 * kPieces);
  for (int i = 0; i < kPieces; ++i) x(18 * kPieces + i) = dur(rng);
  return x;
}

void expectGradientMatches(const SampledPenalty& penalty, unsigned seed, const std::string& what) {
  const Eigen::VectorXd x = randomTrajectory(seed);
  Eigen::VectorXd grad;
  const double cost = evaluate(penalty, x, &grad);
  ASSERT_GT(cost, 0.0) << what << ": the test must exercise an active penalty";
  auto f = [&](const Eigen::VectorXd& y) { return evaluate(penalty, y, nullptr); };
  const double scale = 1e-6 * grad.cwiseAbs().maxCoeff();
  for (int i = 0; i < x.size(); ++i) {
    const double fd = gpa::test::centralDifference(f, x, i);
    EXPECT_LT(gpa::test::relativeError(grad(i), fd, std::max(scale, 1e-9)), 1e-6)
        << what << " variable " << i << ": analytic " << grad(i) << " fd " << fd;
  }
}

AnalyticDistanceField sceneNearTrajectory(bool moving) {
  AnalyticDistanceField field;
  field.spheres.push_back(
      {Vector3d(1.2, 0.4, 0.3), 0.6, moving ? Vector3d(0.3, -0.2, 0.1) : Vector3d::Zero()});
  return field;
}

}  // namespace

TEST(Penalties, FeasibilityGradient) {
  const DynamicLimits limits{1.0, 1.0, 1.0};
  for (unsigned seed : {1u, 2u, 3u}) {
    expectGradientMatches([&](ConstraintPoints& p) { return feasibilityPenalty(p, limits, 2.0); },
                          seed, "J_d");
  }
}

TEST(Penalties, CollisionGradientStatic) {
  const AnalyticDistanceField field = sceneNearTrajectory(false);
  expectGradientMatches([&](ConstraintPoints& p) { return collisionPenalty(p, field, 1.5, 3.0); },
                        4, "J_c");
}

TEST(Penalties, CollisionGradientMovingObstacleReachesEarlierDurations) {
  const AnalyticDistanceField field = sceneNearTrajectory(true);
  ASSERT_TRUE(field.timeVarying());
  expectGradientMatches([&](ConstraintPoints& p) { return collisionPenalty(p, field, 1.5, 3.0); },
                        5, "J_c moving");
}

TEST(Penalties, VisibilityRatioGradient) {
  const AnalyticDistanceField field = sceneNearTrajectory(false);
  const VisibilityParams params;  // N = 20, rho = 0.8
  const Vector3d target(4.0, 1.0, 0.5);
  expectGradientMatches(
      [&](ConstraintPoints& p) { return visibilityPenalty(p, field, target, params, 1.0); }, 6,
      "J_vis");
}

TEST(Penalties, VisibilityGradientAtEveryPointStride) {
  const AnalyticDistanceField field = sceneNearTrajectory(false);
  const Vector3d target(4.0, 1.0, 0.5);
  for (int stride : {1, 2, 3, 5, kKappa, kKappa + 4}) {
    VisibilityParams params;
    params.point_stride = stride;
    expectGradientMatches(
        [&](ConstraintPoints& p) { return visibilityPenalty(p, field, target, params, 1.0); }, 6,
        "J_vis stride " + std::to_string(stride));
  }
}

// The strided J_vis is the plain trapezoidal rule on the nodes j = 0, s, 2s, ..., kappa of each
// piece, worked out here from the node times and visibilityCost alone.
TEST(Penalties, VisibilityIsTheTrapezoidRuleOnTheStridedNodes) {
  const AnalyticDistanceField field = sceneNearTrajectory(false);
  const Vector3d target(4.0, 1.0, 0.5);
  const Eigen::VectorXd x = randomTrajectory(12);
  const Eigen::MatrixX3d c = Eigen::Map<const Eigen::MatrixX3d>(x.data(), 6 * kPieces, 3);
  const Eigen::VectorXd T = x.tail(kPieces);
  for (int stride : {1, 3, kKappa}) {
    VisibilityParams params;
    params.point_stride = stride;
    ConstraintPoints points;
    points.sample(c, T, kKappa);
    const double penalty = visibilityPenalty(points, field, target, params, 2.5);
    double expected = 0.0;
    for (int i = 0; i < kPieces; ++i) {
      std::vector<int> nodes;
      for (int j = 0; j < kKappa; j += stride) nodes.push_back(j);
      nodes.push_back(kKappa);
      auto F = [&](int j) {
        const ConstraintPoint& p = points.points()[static_cast<size_t>(points.index(i, j))];
        Vector3d gp;
        double gt;
        return visibilityCost(field, p.pos, p.t_abs, target, params, gp, gt);
      };
      for (size_t n = 0; n + 1 < nodes.size(); ++n) {
        const double h = (nodes[n + 1] - nodes[n]) * T(i) / kKappa;
        expected += 0.5 * h * (F(nodes[n]) + F(nodes[n + 1]));
      }
    }
    ASSERT_GT(expected, 0.0);
    EXPECT_NEAR(penalty, 2.5 * expected, 1e-12 * expected) << "stride " << stride;
  }
}

TEST(Penalties, VisibilityIros2021Gradient) {
  const AnalyticDistanceField field = sceneNearTrajectory(false);
  VisibilityParams params;
  params.form = VisibilityForm::kIros2021;
  const Vector3d target(4.0, 1.0, 0.5);
  expectGradientMatches(
      [&](ConstraintPoints& p) { return visibilityPenalty(p, field, target, params, 1.0); }, 7,
      "J_vis IROS-2021");
}

TEST(Penalties, VisibilityGradientMovingObstacle) {
  const AnalyticDistanceField field = sceneNearTrajectory(true);
  const Vector3d target(4.0, 1.0, 0.5);
  expectGradientMatches(
      [&](ConstraintPoints& p) { return visibilityPenalty(p, field, target, {}, 1.0); }, 8,
      "J_vis moving");
}

TEST(Penalties, UniformityGradient) {
  for (unsigned seed : {9u, 10u}) {
    expectGradientMatches([&](ConstraintPoints& p) { return uniformityPenalty(p, 5.0); }, seed,
                          "J_u");
  }
}

TEST(Penalties, SpeedTrackingGradient) {
  expectGradientMatches([&](ConstraintPoints& p) { return speedTrackingPenalty(p, 6.0, 1.0); }, 11,
                        "J_s");
}

TEST(Penalties, ExecutionTimeIsTheSumOfDurations) {
  Eigen::VectorXd T(3);
  T << 0.5, 1.0, 2.0;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3);
  EXPECT_DOUBLE_EQ(executionTimePenalty(T, 10.0, g), 35.0);
  EXPECT_EQ(g, Eigen::VectorXd::Constant(3, 10.0));
}

TEST(Penalties, FeasibilityOfConstantVelocityIsExact) {
  // One piece at constant velocity 3 m/s for T = 2 s with max_v = 2: J_d = T (9 - 4)^3 exactly,
  // since the trapezoidal rule integrates a constant exactly.
  Eigen::MatrixX3d c = Eigen::MatrixX3d::Zero(6, 3);
  c(1, 0) = 3.0;
  Eigen::VectorXd T(1);
  T << 2.0;
  ConstraintPoints points;
  points.sample(c, T, 10);
  EXPECT_NEAR(feasibilityPenalty(points, {2.0, 100.0, 100.0}, 1.0), 2.0 * 125.0, 1e-9);
  ConstraintPoints under;
  under.sample(c, T, 10);
  EXPECT_EQ(feasibilityPenalty(under, {3.5, 100.0, 100.0}, 1.0), 0.0);
}

TEST(Penalties, UniformityIsZeroForEvenSpacingAtAnySpeed) {
  for (double speed : {0.5, 2.0, 8.0}) {
    Eigen::MatrixX3d c = Eigen::MatrixX3d::Zero(12, 3);
    c(1, 0) = speed;
    c(6, 0) = speed * 1.0;  // second piece starts where the first ends (T = 1)
    c(7, 0) = speed;
    Eigen::VectorXd T(2);
    T << 1.0, 1.0;
    ConstraintPoints points;
    points.sample(c, T, 8);
    EXPECT_NEAR(uniformityPenalty(points, 1.0), 0.0, 1e-20) << speed;
  }
}

TEST(Penalties, VisibilityRatioOfAnOpenViewIsLarge) {
  AnalyticDistanceField field;
  field.spheres.push_back({Vector3d(2.0, 1.0, 0.0), 0.5, Vector3d::Zero()});
  const Vector3d p(0, 0, 0), target(4, 0, 0);
  // Ball k has its centre at (4k/20, 0, 0): Xi = sqrt((x - 2)^2 + 1) - 0.5, l = x.
  double expected = 1e9;
  for (int k = 1; k < 20; ++k) {
    const double x = 4.0 * k / 20.0;
    expected = std::min(expected, (std::sqrt((x - 2.0) * (x - 2.0) + 1.0) - 0.5) / x);
  }
  EXPECT_NEAR(visibilityRatio(field, p, 0.0, target, 20), expected, 1e-12);
  EXPECT_LT(expected, 0.8);
  Eigen::Vector3d g;
  double gt;
  EXPECT_GT(visibilityCost(field, p, 0.0, target, {}, g, gt), 0.0);
  EXPECT_GT(g.y(), 0.0);  // cost rises toward the obstacle: moving away (-y) improves visibility
}
