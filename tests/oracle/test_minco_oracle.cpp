// MincoS3 against two independent dense references (tests/common/minco_oracle.hpp): the dense
// MINCO system solved by partial-pivoting LU, and the KKT system of the minimum-jerk QP.
// Error measure: per piece, max |c - c_ref| over the 6x3 block divided by max |c_ref| of that
// block (pieces of different durations have very different coefficient scales); the test takes
// the worst piece. Tolerance 1e-8 for every M in 1..40.
#include <gtest/gtest.h>

#include <algorithm>

#include "common/minco_oracle.hpp"
#include "planner/traj/minco.hpp"

using gpa::traj::MincoS3;

namespace {

double worstPieceRelativeError(const Eigen::MatrixX3d& c, const Eigen::MatrixX3d& ref) {
  double worst = 0.0;
  for (int i = 0; i < c.rows() / 6; ++i) {
    const double scale = ref.middleRows<6>(6 * i).cwiseAbs().maxCoeff();
    const double err = (c.middleRows<6>(6 * i) - ref.middleRows<6>(6 * i)).cwiseAbs().maxCoeff();
    worst = std::max(worst, err / scale);
  }
  return worst;
}

MincoS3 solvedMinco(const gpa::test::MincoProblem& p) {
  MincoS3 minco;
  minco.reset(p.head, p.tail, static_cast<int>(p.T.size()));
  minco.setParameters(p.q, p.T);
  return minco;
}

constexpr double kTol = 1e-8;
constexpr int kMaxPieces = 40;

}  // namespace

TEST(MincoOracle, MatchesDenseSystemForAllPieceCounts) {
  for (int M = 1; M <= kMaxPieces; ++M) {
    const auto p = gpa::test::randomMincoProblem(M, 1000u + static_cast<unsigned>(M));
    const MincoS3 minco = solvedMinco(p);
    const Eigen::MatrixX3d ref = gpa::test::denseMincoCoefficients(p.head, p.tail, p.q, p.T);
    EXPECT_LE(worstPieceRelativeError(minco.coefficients(), ref), kTol) << "M = " << M;
  }
}

TEST(MincoOracle, MatchesMinimumJerkKktSolutionForAllPieceCounts) {
  for (int M = 1; M <= kMaxPieces; ++M) {
    const auto p = gpa::test::randomMincoProblem(M, 2000u + static_cast<unsigned>(M));
    const MincoS3 minco = solvedMinco(p);
    const Eigen::MatrixX3d ref = gpa::test::kktMinimumJerkCoefficients(p.head, p.tail, p.q, p.T);
    EXPECT_LE(worstPieceRelativeError(minco.coefficients(), ref), kTol) << "M = " << M;
  }
}

TEST(MincoOracle, EnergyEqualsKktObjective) {
  for (int M = 1; M <= kMaxPieces; ++M) {
    const auto p = gpa::test::randomMincoProblem(M, 3000u + static_cast<unsigned>(M));
    const MincoS3 minco = solvedMinco(p);
    const Eigen::MatrixX3d ref = gpa::test::kktMinimumJerkCoefficients(p.head, p.tail, p.q, p.T);
    const double objective = gpa::test::jerkEnergyFromGram(ref, p.T);
    EXPECT_NEAR(minco.energy(), objective, kTol * objective) << "M = " << M;
  }
}

// Optimality from the other side: any other C2 interpolant of the same data has at least MINCO's
// jerk energy. Such interpolants are built by prescribing random jerk and snap at the end of
// each inner piece instead of requiring their continuity (still one 6x6 condition set per piece).
TEST(MincoOracle, NoOtherC2InterpolantHasLowerJerkEnergy) {
  const int M = 6;
  const auto p = gpa::test::randomMincoProblem(M, 77u);
  MincoS3 minco;
  minco.reset(p.head, p.tail, M);
  minco.setParameters(p.q, p.T);
  const double best = minco.energy();
  std::mt19937 rng(5u);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    auto sys = gpa::test::assembleDenseMinco(p.head, p.tail, p.q, p.T);
    for (int i = 0; i + 1 < M; ++i) {
      // Rows 6i+3 and 6i+4 become "jerk_i(T_i) = x" and "snap_i(T_i) = y" for random x, y.
      for (int r : {6 * i + 3, 6 * i + 4}) {
        for (int k = 0; k < 6; ++k) sys.A(r, 6 * (i + 1) + k) = 0.0;
        for (int k = 0; k < 3; ++k) sys.rhs(r, k) = 10.0 * unit(rng);
      }
    }
    const Eigen::MatrixX3d other = Eigen::PartialPivLU<Eigen::MatrixXd>(sys.A).solve(sys.rhs);
    EXPECT_GE(gpa::test::jerkEnergyFromGram(other, p.T), best * (1.0 - 1e-12));
  }
}
