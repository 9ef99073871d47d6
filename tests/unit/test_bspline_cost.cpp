// EGO-Planner's control-point cost: hand-worked values of each term, the collision penalty's C^1
// join, and every gradient against central finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/bspline_cost.hpp"

namespace gpa::traj {
namespace {

BsplineCostConfig only(double smoothness, double collision, double feasibility) {
  BsplineCostConfig c;
  c.smoothness = smoothness;
  c.collision = collision;
  c.feasibility = feasibility;
  return c;
}

TEST(BsplineCost, HandWorkedValues) {
  // Smoothness: zero on a quadratic's points, 36 per window on i^3 along x.
  std::vector<Eigen::Vector3d> quadratic, cubic;
  for (int i = 0; i < 8; ++i) {
    quadratic.emplace_back(0.5 * i * i - i, 2.0 * i, 1.0);
    cubic.emplace_back(static_cast<double>(i * i * i), 0.0, 0.0);
  }
  EXPECT_NEAR(bsplineCost(quadratic, 0.4, nullptr, only(1, 0, 0)).smoothness, 0.0, 1e-9);
  EXPECT_NEAR(bsplineCost(cubic, 0.4, nullptr, only(1, 0, 0)).smoothness, 36.0 * 5, 1e-9);
  // Collision, one point 0.2 m from a sphere's surface (s_f = 0.5: e = 0.3), and one 0.2 m
  // inside it (e = 0.7: 3 s_f e^2 - 3 s_f^2 e + s_f^3 = 0.335).
  AnalyticDistanceField field;
  field.spheres.push_back({Eigen::Vector3d::Zero(), 1.0, Eigen::Vector3d::Zero()});
  EXPECT_NEAR(bsplineCost({Eigen::Vector3d(1.2, 0, 0)}, 0.4, &field, only(0, 1, 0)).collision,
              0.027, 1e-12);
  EXPECT_NEAR(bsplineCost({Eigen::Vector3d(0.8, 0, 0)}, 0.4, &field, only(0, 1, 0)).collision,
              0.335, 1e-12);
  EXPECT_EQ(bsplineCost({Eigen::Vector3d(1.6, 0, 0)}, 0.4, &field, only(0, 1, 0)).collision, 0.0);
  // Inflated by 0.2 m (the drone's radius), the point 0.2 m out stands on the surface: e = 0.5.
  BsplineCostConfig inflated = only(0, 1, 0);
  inflated.inflation = 0.2;
  EXPECT_NEAR(bsplineCost({Eigen::Vector3d(1.2, 0, 0)}, 0.4, &field, inflated).collision, 0.125,
              1e-12);
  // Feasibility: 1 m in one span of 0.25 s is 4 m/s on x, 2 over the limit: 2^2 / ts^2 x 0.1.
  const BsplineCostTerms f = bsplineCost({Eigen::Vector3d::Zero(), Eigen::Vector3d(1, 0, 0)}, 0.25,
                                         nullptr, only(0, 0, 0.1));
  EXPECT_NEAR(f.feasibility, 0.1 * 4.0 * 16.0, 1e-12);
  // ... and 1.9 m/s on each axis is within the per-axis box (3.3 m/s along the diagonal).
  EXPECT_EQ(bsplineCost({Eigen::Vector3d::Zero(), Eigen::Vector3d(0.475, 0.475, 0.475)}, 0.25,
                        nullptr, only(0, 0, 1))
                .feasibility,
            0.0);
}

TEST(BsplineCost, TheCollisionPenaltyJoinsItsQuadraticSmoothly) {
  // At e = s_f (the point on the surface) both pieces give s_f^3 and the slope 3 s_f^2.
  AnalyticDistanceField field;
  field.spheres.push_back({Eigen::Vector3d::Zero(), 1.0, Eigen::Vector3d::Zero()});
  const BsplineCostConfig c = only(0, 1, 0);
  const double h = 1e-7;
  const double below = bsplineCost({Eigen::Vector3d(1.0 + h, 0, 0)}, 0.4, &field, c).collision;
  const double above = bsplineCost({Eigen::Vector3d(1.0 - h, 0, 0)}, 0.4, &field, c).collision;
  EXPECT_NEAR(0.5 * (below + above), 0.125, 1e-9);
  EXPECT_NEAR((above - below) / (2 * h), 3.0 * 0.25, 1e-5);
}

TEST(BsplineCost, GradientsMatchFiniteDifferences) {
  AnalyticDistanceField field;
  field.spheres.push_back({Eigen::Vector3d(1.0, 0.2, 1.0), 0.6, Eigen::Vector3d::Zero()});
  field.cylinders.push_back({Eigen::Vector2d(2.5, -0.3), 0.3, 0.0, 3.0});
  std::mt19937_64 rng(9);
  std::normal_distribution<double> jitter(0.0, 0.25);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < 14; ++i)  // through both obstacles, unevenly spaced (some spans too fast)
    q.emplace_back(0.3 * i + jitter(rng), 0.1 * i + jitter(rng), 1.0 + jitter(rng));
  const double ts = 0.2;
  BsplineCostConfig all;
  all.max_v = 1.5;
  all.max_a = 4.0;
  for (const BsplineCostConfig& c : {only(1, 0, 0), only(0, 1, 0), only(0, 0, 1), all}) {
    std::vector<Eigen::Vector3d> g;
    const double f0 = bsplineCost(q, ts, &field, c, &g).total();
    EXPECT_GT(f0, 0.0);
    const double h = 1e-6;
    for (std::size_t i = 0; i < q.size(); ++i) {
      for (int k = 0; k < 3; ++k) {
        std::vector<Eigen::Vector3d> plus = q, minus = q;
        plus[i][k] += h;
        minus[i][k] -= h;
        const double fd =
            (bsplineCost(plus, ts, &field, c).total() - bsplineCost(minus, ts, &field, c).total()) /
            (2 * h);
        EXPECT_NEAR(g[i][k], fd, 1e-5 * (1.0 + std::abs(fd))) << "point " << i << " axis " << k;
      }
    }
  }
}

}  // namespace
}  // namespace gpa::traj
