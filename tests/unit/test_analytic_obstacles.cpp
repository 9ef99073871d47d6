// Exact signed distances of spheres, vertical cylinders and boxes: known values, brute force
// over the surface, and gradients against central differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/traj/analytic_obstacles.hpp"

using namespace gpa::traj;
using Eigen::Vector3d;

namespace {

// Brute force: distance to a dense sampling of the surface (sign from an inside test).
double bruteForceCylinder(const VerticalCylinder& c, const Vector3d& p) {
  double best = 1e9;
  const int n_angle = 720, n_height = 200, n_radius = 100;
  for (int a = 0; a < n_angle; ++a) {
    const double th = 2.0 * M_PI * a / n_angle;
    for (int h = 0; h <= n_height; ++h) {
      const double z = c.z_min + (c.z_max - c.z_min) * h / n_height;
      const Vector3d s(c.center.x() + c.radius * std::cos(th),
                       c.center.y() + c.radius * std::sin(th), z);
      best = std::min(best, (p - s).norm());
    }
    for (int r = 0; r <= n_radius; ++r) {
      const double rr = c.radius * r / n_radius;
      for (double z : {c.z_min, c.z_max}) {
        const Vector3d s(c.center.x() + rr * std::cos(th), c.center.y() + rr * std::sin(th), z);
        best = std::min(best, (p - s).norm());
      }
    }
  }
  const bool inside =
      (p.head<2>() - c.center).norm() < c.radius && p.z() > c.z_min && p.z() < c.z_max;
  return inside ? -best : best;
}

}  // namespace

TEST(AnalyticObstacles, SphereKnownValuesAndMotion) {
  Sphere s{Vector3d(1, 2, 3), 0.5, Vector3d(1, 0, 0)};
  EXPECT_NEAR(signedDistance(s, Vector3d(1, 2, 5), 0.0).distance, 1.5, 1e-15);
  EXPECT_NEAR(signedDistance(s, Vector3d(1, 2, 3), 0.0).distance, -0.5, 1e-15);
  // After 2 s the centre is at (3, 2, 3).
  const DistanceSample d = signedDistance(s, Vector3d(5, 2, 3), 2.0);
  EXPECT_NEAR(d.distance, 1.5, 1e-15);
  EXPECT_NEAR(d.rate, -1.0, 1e-15);  // approaching at 1 m/s
}

TEST(AnalyticObstacles, CylinderMatchesBruteForce) {
  const VerticalCylinder c{Eigen::Vector2d(0.5, -0.3), 0.4, 0.0, 2.0};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5), z(-1.0, 3.0);
  for (int i = 0; i < 40; ++i) {
    const Vector3d p(u(rng), u(rng), z(rng));
    EXPECT_NEAR(signedDistance(c, p).distance, bruteForceCylinder(c, p), 6e-3) << p.transpose();
  }
}

TEST(AnalyticObstacles, BoxKnownValues) {
  const Box b{Vector3d(0, 0, 0), Vector3d(2, 1, 1)};
  EXPECT_NEAR(signedDistance(b, Vector3d(3, 0.5, 0.5)).distance, 1.0, 1e-15);
  EXPECT_NEAR(signedDistance(b, Vector3d(3, 2, 0.5)).distance, std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(signedDistance(b, Vector3d(3, 2, 2)).distance, std::sqrt(3.0), 1e-15);
  EXPECT_NEAR(signedDistance(b, Vector3d(1.0, 0.5, 0.9)).distance, -0.1, 1e-15);
  EXPECT_EQ(signedDistance(b, Vector3d(1.0, 0.5, 0.9)).gradient, Vector3d(0, 0, 1));
}

TEST(AnalyticObstacles, GradientsMatchFiniteDifferences) {
  AnalyticDistanceField field;
  field.spheres.push_back({Vector3d(0, 0, 1), 0.5, Vector3d::Zero()});
  field.cylinders.push_back({Eigen::Vector2d(3, 0), 0.3, 0.0, 2.0});
  field.boxes.push_back({Vector3d(-3, -1, 0), Vector3d(-2, 1, 1.5)});
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-4.0, 4.0), z(-0.5, 2.5);
  const double h = 1e-6;
  for (int i = 0; i < 200; ++i) {
    const Vector3d p(u(rng), u(rng), z(rng));
    const DistanceSample d = field.evaluate(p, 0.0);
    for (int a = 0; a < 3; ++a) {
      Vector3d dp = Vector3d::Zero();
      dp(a) = h;
      const double fd =
          (field.evaluate(p + dp, 0.0).distance - field.evaluate(p - dp, 0.0).distance) / (2 * h);
      EXPECT_NEAR(d.gradient(a), fd, 1e-5) << p.transpose();
    }
  }
}

TEST(AnalyticObstacles, EmptyFieldIsFarAndStatic) {
  AnalyticDistanceField field;
  EXPECT_TRUE(field.empty());
  EXPECT_FALSE(field.timeVarying());
  EXPECT_EQ(field.evaluate(Vector3d(1, 2, 3), 0.0).distance, AnalyticDistanceField::kEmptyDistance);
  field.spheres.push_back({Vector3d::Zero(), 1.0, Vector3d(0, 1, 0)});
  EXPECT_TRUE(field.timeVarying());
}
