// The uniform cubic B-spline against independent truth: the Cox-de Boor recursion on its knot
// vector, central finite differences for its derivatives, its own quintic pieces, the convex hull
// of its velocity points, and a cubic polynomial that a fit must reproduce exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/traj/uniform_bspline.hpp"

namespace gpa::traj {
namespace {

// N_{j,p}(t) by the Cox-de Boor recursion on knots u (half-open intervals; the last point of the
// domain is taken from the left).
double coxDeBoor(const std::vector<double>& u, int j, int p, double t) {
  if (p == 0) {
    const bool last = t == u.back() && u[static_cast<std::size_t>(j + 1)] == u.back() &&
                      u[static_cast<std::size_t>(j)] < u[static_cast<std::size_t>(j + 1)];
    return (u[static_cast<std::size_t>(j)] <= t && t < u[static_cast<std::size_t>(j + 1)]) || last
               ? 1.0
               : 0.0;
  }
  const double uj = u[static_cast<std::size_t>(j)], ujp = u[static_cast<std::size_t>(j + p)],
               uj1 = u[static_cast<std::size_t>(j + 1)],
               ujp1 = u[static_cast<std::size_t>(j + p + 1)];
  double left = 0.0, right = 0.0;
  if (ujp > uj) left = (t - uj) / (ujp - uj) * coxDeBoor(u, j, p - 1, t);
  if (ujp1 > uj1) right = (ujp1 - t) / (ujp1 - uj1) * coxDeBoor(u, j + 1, p - 1, t);
  return left + right;
}

std::vector<Eigen::Vector3d> randomPoints(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < n; ++i) q.emplace_back(d(rng), d(rng), d(rng));
  return q;
}

TEST(UniformBspline, EqualsTheCoxDeBoorRecursionOnItsKnots) {
  const double ts = 0.37;
  const std::vector<Eigen::Vector3d> q = randomPoints(9, 1);
  const UniformBspline s(q, ts);
  ASSERT_EQ(s.segmentCount(), 6);
  EXPECT_DOUBLE_EQ(s.duration(), 6 * ts);
  // Degree 3, knots u_j = (j - 3) ts, j = 0..N+3: the domain [u_3, u_N] = [0, 6 ts].
  std::vector<double> knots;
  for (int j = 0; j < static_cast<int>(q.size()) + 4; ++j) knots.push_back((j - 3) * ts);
  for (int k = 0; k <= 120; ++k) {
    const double t = s.duration() * k / 120.0;
    Eigen::Vector3d truth = Eigen::Vector3d::Zero();
    for (int j = 0; j < static_cast<int>(q.size()); ++j)
      truth += coxDeBoor(knots, j, 3, t) * q[static_cast<std::size_t>(j)];
    EXPECT_LT((s.position(t) - truth).norm(), 1e-12) << "t " << t;
  }
}

TEST(UniformBspline, DerivativesMatchFiniteDifferencesAndItsPieces) {
  const double ts = 0.5;
  const UniformBspline s(randomPoints(8, 2), ts);
  const Trajectory traj = s.toTrajectory();
  ASSERT_EQ(traj.pieceCount(), s.segmentCount());
  EXPECT_NEAR(traj.duration(), s.duration(), 1e-12);
  const double h = 1e-5;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> at(h, s.duration() - h);
  for (int k = 0; k < 200; ++k) {
    const double t = at(rng);
    for (int n = 1; n <= 3; ++n) {
      const Eigen::Vector3d fd =
          (s.derivative(t + h, n - 1) - s.derivative(t - h, n - 1)) / (2 * h);
      EXPECT_LT((s.derivative(t, n) - fd).norm(), 1e-5 * (1.0 + fd.norm())) << "n " << n;
    }
    const auto [i, local] = traj.locate(t);
    for (int n = 0; n <= 3; ++n)
      EXPECT_LT((traj.piece(i).derivative(local, n) - s.derivative(t, n)).norm(), 1e-9);
  }
}

TEST(UniformBspline, EachAxisOfItsVelocityStaysWithinItsVelocityPoints) {
  const UniformBspline s(randomPoints(12, 4), 0.3);
  const std::vector<Eigen::Vector3d> v = s.velocityPoints(), a = s.accelerationPoints();
  ASSERT_EQ(v.size(), 11u);
  ASSERT_EQ(a.size(), 10u);
  Eigen::Vector3d vlo = v[0], vhi = v[0], alo = a[0], ahi = a[0];
  for (const auto& x : v) vlo = vlo.cwiseMin(x), vhi = vhi.cwiseMax(x);
  for (const auto& x : a) alo = alo.cwiseMin(x), ahi = ahi.cwiseMax(x);
  for (int k = 0; k <= 1000; ++k) {
    const double t = s.duration() * k / 1000.0;
    const Eigen::Vector3d vel = s.derivative(t, 1), acc = s.derivative(t, 2);
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(vel[d], vlo[d] - 1e-12);
      EXPECT_LE(vel[d], vhi[d] + 1e-12);
      EXPECT_GE(acc[d], alo[d] - 1e-12);
      EXPECT_LE(acc[d], ahi[d] + 1e-12);
    }
  }
}

TEST(UniformBspline, AFitReproducesACubicPolynomialExactly) {
  // p(t) = c0 + c1 t + c2 t^2 + c3 t^3 per axis: a uniform cubic B-spline holds it exactly, so the
  // least-squares fit through its samples and end derivatives has no residual.
  Eigen::Matrix<double, 4, 3> c;
  c << 1.0, -2.0, 0.5,  //
      0.8, 0.3, -0.2,   //
      -0.4, 0.1, 0.05,  //
      0.03, -0.02, 0.01;
  auto p = [&](double t, int n) {
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    for (int k = n; k < 4; ++k) {
      double f = 1.0;
      for (int m = 0; m < n; ++m) f *= k - m;
      r += f * std::pow(t, k - n) * c.row(k).transpose();
    }
    return r;
  };
  const double ts = 0.4;
  const int segments = 10;
  std::vector<Eigen::Vector3d> samples;
  for (int j = 0; j <= segments; ++j) samples.push_back(p(j * ts, 0));
  BoundaryState start, end;
  start << p(0, 0), p(0, 1), p(0, 2);
  end << p(segments * ts, 0), p(segments * ts, 1), p(segments * ts, 2);
  const UniformBspline s = UniformBspline::fit(samples, ts, start, end);
  ASSERT_EQ(s.segmentCount(), segments);  // sample j is the knot at j ts
  for (int k = 0; k <= 200; ++k) {
    const double t = segments * ts * k / 200.0;
    for (int n = 0; n <= 3; ++n)
      EXPECT_LT((s.derivative(t, n) - p(t, n)).norm(), 1e-9) << "t " << t << " n " << n;
  }
}

TEST(UniformBspline, ItsBoundaryPointsGiveTheStateExactly) {
  BoundaryState state;
  state << Eigen::Vector3d(1, -2, 0.5), Eigen::Vector3d(0.7, 0.2, -0.1),
      Eigen::Vector3d(-1.5, 0.4, 2.0);
  const double ts = 0.3;
  const auto head = UniformBspline::boundaryPoints(state, ts);
  std::vector<Eigen::Vector3d> q(head.begin(), head.end());
  q.emplace_back(3, 3, 3);
  const UniformBspline s(q, ts);
  for (int n = 0; n < 3; ++n) EXPECT_LT((s.derivative(0.0, n) - state.col(n)).norm(), 1e-12);
  // At the end: the last three points of the mirrored spline.
  std::vector<Eigen::Vector3d> r = {Eigen::Vector3d(3, 3, 3)};
  r.insert(r.end(), head.begin(), head.end());
  const UniformBspline e(r, ts);
  for (int n = 0; n < 3; ++n)
    EXPECT_LT((e.derivative(e.duration(), n) - state.col(n)).norm(), 1e-12) << n;
}

TEST(UniformBspline, RefusesWhatIsNotACurve) {
  EXPECT_THROW(UniformBspline(randomPoints(3, 5), 0.4), std::invalid_argument);
  EXPECT_THROW(UniformBspline(randomPoints(4, 5), 0.0), std::invalid_argument);
  std::vector<Eigen::Vector3d> q = randomPoints(5, 5);
  q[2].y() = NAN;
  try {
    UniformBspline(q, 0.4);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "uniform B-spline: control point 2 is not finite");
  }
  const BoundaryState zero = BoundaryState::Zero();
  EXPECT_THROW(UniformBspline::fit({Eigen::Vector3d::Zero()}, 0.4, zero, zero),
               std::invalid_argument);
  EXPECT_THROW(UniformBspline::fit(randomPoints(3, 6), -1.0, zero, zero), std::invalid_argument);
  EXPECT_THROW(UniformBspline(randomPoints(5, 7), 0.4).derivative(0.1, 4), std::invalid_argument);
}

}  // namespace
}  // namespace gpa::traj
