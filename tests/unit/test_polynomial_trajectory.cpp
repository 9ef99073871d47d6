// The piecewise-polynomial trajectory type: derivatives of a known polynomial, locating global
// time across pieces, duration and sampling.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/traj/polynomial_trajectory.hpp"

using namespace gpa::traj;

namespace {

// p(t) = t^5 on x, 2 + 3t on y, 0 on z: a piece with analytic derivatives.
Piece knownPiece(double T) {
  Piece p;
  p.duration = T;
  p.coeffs(5, 0) = 1.0;
  p.coeffs(0, 1) = 2.0;
  p.coeffs(1, 1) = 3.0;
  return p;
}

}  // namespace

TEST(PolynomialTrajectory, PieceDerivativesAreAnalytic) {
  const Piece p = knownPiece(2.0);
  const double t = 1.3;
  EXPECT_NEAR(p.position(t).x(), std::pow(t, 5), 1e-12);
  EXPECT_NEAR(p.velocity(t).x(), 5 * std::pow(t, 4), 1e-12);
  EXPECT_NEAR(p.acceleration(t).x(), 20 * std::pow(t, 3), 1e-12);
  EXPECT_NEAR(p.jerk(t).x(), 60 * t * t, 1e-12);
  EXPECT_NEAR(p.derivative(t, 4).x(), 120 * t, 1e-12);
  EXPECT_NEAR(p.position(t).y(), 2 + 3 * t, 1e-12);
  EXPECT_NEAR(p.velocity(t).y(), 3.0, 1e-12);
  EXPECT_EQ(p.acceleration(t).y(), 0.0);
  const auto B = basisDerivatives(t);
  for (int n = 0; n < 5; ++n) EXPECT_LT((B.col(n) - basisDerivative(t, n)).norm(), 1e-12) << n;
}

TEST(PolynomialTrajectory, LocatesGlobalTimeAcrossPieces) {
  const Trajectory traj({knownPiece(1.0), knownPiece(2.0), knownPiece(0.5)});
  EXPECT_DOUBLE_EQ(traj.duration(), 3.5);
  EXPECT_EQ(traj.locate(-1.0), std::make_pair(0, 0.0));
  EXPECT_EQ(traj.locate(0.5).first, 0);
  const auto [i, local] = traj.locate(2.25);
  EXPECT_EQ(i, 1);
  EXPECT_NEAR(local, 1.25, 1e-12);
  EXPECT_EQ(traj.locate(3.25).first, 2);
  EXPECT_EQ(traj.locate(10.0), std::make_pair(2, 0.5));  // clamped at the end
  EXPECT_NEAR(traj.position(2.25).x(), std::pow(1.25, 5), 1e-12);
}

TEST(PolynomialTrajectory, SamplesIncludeBothEnds) {
  const Trajectory traj({knownPiece(1.0), knownPiece(1.0)});
  const auto s = traj.samplePositions(0.3);
  ASSERT_EQ(s.size(), 8u);  // 0, 0.3, ..., 1.8, and 2.0
  EXPECT_LT((s.front() - traj.position(0.0)).norm(), 1e-12);
  EXPECT_LT((s.back() - traj.position(2.0)).norm(), 1e-12);
  EXPECT_TRUE(traj.samplePositions(0.0).empty());
  EXPECT_TRUE(Trajectory().samplePositions(0.1).empty());
}
