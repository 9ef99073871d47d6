// MincoS3 (paper Sec. V-B): boundary conditions, interpolation, C4 continuity, the closed-form
// energy against quadrature and an analytic case, and the differentiable layer against central
// differences. Gradient tolerance: |fd - analytic| <= 1e-6 * max(|analytic|, 1e-3 * ||grad||_inf)
// per entry (the floor keeps near-zero entries from demanding absolute accuracy below round-off).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "common/minco_oracle.hpp"
#include "planner/traj/minco.hpp"

using gpa::test::MincoProblem;
using gpa::test::randomMincoProblem;
using gpa::traj::MincoS3;

namespace {

MincoS3 solved(const MincoProblem& p) {
  MincoS3 m;
  m.reset(p.head, p.tail, static_cast<int>(p.T.size()));
  m.setParameters(p.q, p.T);
  return m;
}

// K(c, T) = J_e + sum w .* c.^2 + sum a_i T_i^2, a smooth objective touching every coefficient.
struct TestObjective {
  Eigen::MatrixX3d w;
  Eigen::VectorXd a;

  TestObjective(int M, unsigned seed) : w(6 * M, 3), a(M) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> dist(0.1, 2.0);
    for (int i = 0; i < w.size(); ++i) w.data()[i] = dist(rng);
    for (int i = 0; i < M; ++i) a(i) = dist(rng) * 10.0;
  }
  double value(const MincoS3& m) const {
    return m.energy() + w.cwiseProduct(m.coefficients().cwiseAbs2()).sum() +
           a.dot(m.durations().cwiseAbs2());
  }
  // Partials treating c as free.
  void partials(const MincoS3& m, Eigen::MatrixX3d& gradC, Eigen::VectorXd& gradT) const {
    gradC = 2.0 * w.cwiseProduct(m.coefficients());
    gradT = 2.0 * a.cwiseProduct(m.durations());
    m.addEnergyGradient(gradC, gradT);
  }
};

// Fourth-order central difference of f at x along a unit step h.
template <typename F>
double centralDifference(F&& f, double h) {
  return (8.0 * (f(h) - f(-h)) - (f(2.0 * h) - f(-2.0 * h))) / (12.0 * h);
}

void expectGradientClose(const Eigen::VectorXd& analytic, const Eigen::VectorXd& numeric,
                         const char* what) {
  ASSERT_EQ(analytic.size(), numeric.size());
  const double floor = 1e-3 * std::max(analytic.cwiseAbs().maxCoeff(), 1e-300);
  for (int i = 0; i < analytic.size(); ++i) {
    const double scale = std::max(std::abs(analytic(i)), floor);
    EXPECT_LE(std::abs(analytic(i) - numeric(i)), 1e-6 * scale)
        << what << " entry " << i << ": analytic " << analytic(i) << ", numeric " << numeric(i);
  }
}

// Total gradient of `value(MincoS3)` w.r.t. (q, T) by central differences, stacked [q; T].
template <typename Value>
Eigen::VectorXd numericalTotalGradient(const MincoProblem& p, Value&& value) {
  const int M = static_cast<int>(p.T.size());
  Eigen::VectorXd g(3 * (M - 1) + M);
  MincoS3 m;
  m.reset(p.head, p.tail, M);
  for (int k = 0; k < 3 * (M - 1); ++k) {
    auto f = [&](double h) {
      Eigen::Matrix3Xd q = p.q;
      q.data()[k] += h;
      m.setParameters(q, p.T);
      return value(m);
    };
    g(k) = centralDifference(f, 1e-3);
  }
  for (int i = 0; i < M; ++i) {
    auto f = [&](double h) {
      Eigen::VectorXd T = p.T;
      T(i) += h;
      m.setParameters(p.q, T);
      return value(m);
    };
    g(3 * (M - 1) + i) = centralDifference(f, 1e-4 * p.T(i));
  }
  return g;
}

Eigen::VectorXd stack(const Eigen::Matrix3Xd& gq, const Eigen::VectorXd& gT) {
  Eigen::VectorXd g(gq.size() + gT.size());
  g << Eigen::Map<const Eigen::VectorXd>(gq.data(), gq.size()), gT;
  return g;
}

void checkBoundaries(const MincoProblem& p, const gpa::traj::Trajectory& traj) {
  const auto& first = traj.piece(0);
  const auto& last = traj.piece(traj.pieceCount() - 1);
  for (int d = 0; d < 3; ++d) {
    const double hs = std::max(1.0, p.head.col(d).cwiseAbs().maxCoeff());
    const double ts = std::max(1.0, p.tail.col(d).cwiseAbs().maxCoeff());
    EXPECT_LE((first.derivative(0.0, d) - p.head.col(d)).cwiseAbs().maxCoeff(), 1e-12 * hs);
    EXPECT_LE((last.derivative(last.duration, d) - p.tail.col(d)).cwiseAbs().maxCoeff(), 1e-9 * ts)
        << "tail derivative " << d;
  }
}

void checkWaypoints(const MincoProblem& p, const gpa::traj::Trajectory& traj) {
  for (int i = 0; i + 1 < traj.pieceCount(); ++i) {
    const auto& piece = traj.piece(i);
    EXPECT_LE((piece.position(piece.duration) - p.q.col(i)).cwiseAbs().maxCoeff(),
              1e-10 * std::max(1.0, p.q.col(i).cwiseAbs().maxCoeff()))
        << "waypoint " << i;
  }
}

void checkContinuity(const gpa::traj::Trajectory& traj) {
  for (int i = 0; i + 1 < traj.pieceCount(); ++i) {
    const auto& a = traj.piece(i);
    const auto& b = traj.piece(i + 1);
    for (int d = 0; d <= 4; ++d) {
      const Eigen::Vector3d left = a.derivative(a.duration, d);
      const Eigen::Vector3d right = b.derivative(0.0, d);
      const double scale = std::max({1.0, left.cwiseAbs().maxCoeff(), right.cwiseAbs().maxCoeff()});
      EXPECT_LE((left - right).cwiseAbs().maxCoeff(), 1e-9 * scale)
          << "junction " << i << ", derivative " << d;
    }
  }
}

void checkPropagatedGradient(const MincoProblem& p, unsigned seed) {
  const int M = static_cast<int>(p.T.size());
  MincoS3 m = solved(p);
  const TestObjective K(M, seed);
  Eigen::MatrixX3d gradC;
  Eigen::VectorXd gradT;
  K.partials(m, gradC, gradT);
  Eigen::Matrix3Xd gq;
  Eigen::VectorXd gT;
  m.propagateGradient(gradC, gradT, gq, gT);
  ASSERT_EQ(gq.cols(), M - 1);
  ASSERT_EQ(gT.size(), M);
  const Eigen::VectorXd numeric =
      numericalTotalGradient(p, [&](const MincoS3& mm) { return K.value(mm); });
  expectGradientClose(stack(gq, gT), numeric, "dK/d(q,T)");
}

}  // namespace

TEST(Minco, ReproducesBoundaryStates) {
  const auto p = randomMincoProblem(8, 11u);
  checkBoundaries(p, solved(p).trajectory());
}

TEST(Minco, InterpolatesWaypoints) {
  const auto p = randomMincoProblem(8, 12u);
  checkWaypoints(p, solved(p).trajectory());
}

TEST(Minco, IsContinuousUpToSnapAtJunctions) {
  const auto p = randomMincoProblem(12, 13u);
  checkContinuity(solved(p).trajectory());
}

// The textbook case: rest to rest over distance L in time T is L (10 s^3 - 15 s^4 + 6 s^5),
// s = t / T, with jerk energy 720 L^2 / T^5.
TEST(Minco, SinglePieceRestToRestIsTheClassicMinimumJerkPolynomial) {
  const double T = 1.7;
  const Eigen::Vector3d L(2.0, -1.0, 0.5);
  MincoS3 m;
  gpa::traj::BoundaryState head = gpa::traj::BoundaryState::Zero();
  gpa::traj::BoundaryState tail = gpa::traj::BoundaryState::Zero();
  tail.col(0) = L;
  m.reset(head, tail, 1);
  m.setParameters(Eigen::Matrix3Xd(3, 0), Eigen::VectorXd::Constant(1, T));
  Eigen::Matrix<double, 6, 3> expected = Eigen::Matrix<double, 6, 3>::Zero();
  expected.row(3) = 10.0 * L.transpose() / std::pow(T, 3);
  expected.row(4) = -15.0 * L.transpose() / std::pow(T, 4);
  expected.row(5) = 6.0 * L.transpose() / std::pow(T, 5);
  EXPECT_LE((m.coefficients() - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(m.energy(), 720.0 * L.squaredNorm() / std::pow(T, 5), 1e-10);
}

// 5-point Gauss-Legendre (exact to degree 9; |jerk|^2 has degree 4) on 4 sub-intervals per piece.
TEST(Minco, EnergyMatchesGaussLegendreQuadrature) {
  const auto p = randomMincoProblem(9, 14u);
  const MincoS3 m = solved(p);
  const double nodes[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                           0.9061798459386640};
  const double weights[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                             0.4786286704993665, 0.2369268850561891};
  const auto traj = m.trajectory();
  double quad = 0.0;
  for (const auto& piece : traj.pieces()) {
    const int sub = 4;
    const double h = piece.duration / sub;
    for (int s = 0; s < sub; ++s) {
      const double mid = (s + 0.5) * h;
      for (int k = 0; k < 5; ++k) {
        quad += 0.5 * h * weights[k] * piece.jerk(mid + 0.5 * h * nodes[k]).squaredNorm();
      }
    }
  }
  EXPECT_NEAR(m.energy(), quad, 1e-11 * quad);
}

// addEnergyGradient with c treated as free: central differences of the Gram-matrix energy
// (tests/common) in every coefficient and every duration.
TEST(Minco, EnergyPartialsMatchFiniteDifferences) {
  const int M = 5;
  const auto p = randomMincoProblem(M, 15u);
  const MincoS3 m = solved(p);
  Eigen::MatrixX3d gradC = Eigen::MatrixX3d::Zero(6 * M, 3);
  Eigen::VectorXd gradT = Eigen::VectorXd::Zero(M);
  m.addEnergyGradient(gradC, gradT);
  const Eigen::MatrixX3d c = m.coefficients();
  Eigen::VectorXd numC(c.size()), numT(M);
  for (int k = 0; k < c.size(); ++k) {
    numC(k) = centralDifference(
        [&](double h) {
          Eigen::MatrixX3d cc = c;
          cc.data()[k] += h;
          return gpa::test::jerkEnergyFromGram(cc, p.T);
        },
        1e-3 * std::max(1.0, std::abs(c.data()[k])));
  }
  for (int i = 0; i < M; ++i) {
    numT(i) = centralDifference(
        [&](double h) {
          Eigen::VectorXd T = p.T;
          T(i) += h;
          return gpa::test::jerkEnergyFromGram(c, T);
        },
        1e-4 * p.T(i));
  }
  expectGradientClose(Eigen::Map<const Eigen::VectorXd>(gradC.data(), gradC.size()), numC, "dJ/dc");
  expectGradientClose(gradT, numT, "dJ/dT explicit");
}

TEST(Minco, EnergyTotalGradientMatchesFiniteDifferences) {
  const int M = 6;
  const auto p = randomMincoProblem(M, 16u);
  MincoS3 m = solved(p);
  Eigen::MatrixX3d gradC = Eigen::MatrixX3d::Zero(6 * M, 3);
  Eigen::VectorXd gradT = Eigen::VectorXd::Zero(M);
  m.addEnergyGradient(gradC, gradT);
  Eigen::Matrix3Xd gq;
  Eigen::VectorXd gT;
  m.propagateGradient(gradC, gradT, gq, gT);
  const Eigen::VectorXd numeric =
      numericalTotalGradient(p, [](const MincoS3& mm) { return mm.energy(); });
  expectGradientClose(stack(gq, gT), numeric, "dJ/d(q,T)");
}

TEST(Minco, PropagatedGradientOfCompositeObjectiveMatchesFiniteDifferences) {
  checkPropagatedGradient(randomMincoProblem(6, 17u), 99u);
}

TEST(Minco, AddEnergyGradientAccumulates) {
  const int M = 4;
  const auto p = randomMincoProblem(M, 18u);
  const MincoS3 m = solved(p);
  Eigen::MatrixX3d fresh = Eigen::MatrixX3d::Zero(6 * M, 3);
  Eigen::VectorXd freshT = Eigen::VectorXd::Zero(M);
  m.addEnergyGradient(fresh, freshT);
  Eigen::MatrixX3d acc = Eigen::MatrixX3d::Constant(6 * M, 3, 1.5);
  Eigen::VectorXd accT = Eigen::VectorXd::Constant(M, -2.0);
  m.addEnergyGradient(acc, accT);
  EXPECT_LE((acc - fresh - Eigen::MatrixX3d::Constant(6 * M, 3, 1.5)).cwiseAbs().maxCoeff(),
            1e-9 * fresh.cwiseAbs().maxCoeff());
  EXPECT_LE((accT - freshT - Eigen::VectorXd::Constant(M, -2.0)).cwiseAbs().maxCoeff(),
            1e-9 * freshT.cwiseAbs().maxCoeff());
}

TEST(Minco, TrajectoryCarriesCoefficientsAndDurations) {
  const int M = 5;
  const auto p = randomMincoProblem(M, 19u);
  const MincoS3 m = solved(p);
  const auto traj = m.trajectory();
  ASSERT_EQ(traj.pieceCount(), M);
  EXPECT_NEAR(traj.duration(), p.T.sum(), 1e-12);
  for (int i = 0; i < M; ++i) {
    EXPECT_EQ(traj.piece(i).duration, p.T(i));
    EXPECT_EQ(traj.piece(i).coeffs, m.coefficients().middleRows<6>(6 * i));
  }
}

// Buffers are sized by reset: repeated solves keep their storage, give identical results, and
// propagateGradient only resizes outputs of the wrong size. Copies are deep and independent.
TEST(Minco, ReusesBuffersAndCopiesAreIndependent) {
  const int M = 7;
  const auto p = randomMincoProblem(M, 20u);
  MincoS3 m = solved(p);
  const double* coeffData = m.coefficients().data();
  const double* durData = m.durations().data();
  const Eigen::MatrixX3d first = m.coefficients();
  Eigen::MatrixX3d gradC = Eigen::MatrixX3d::Ones(6 * M, 3);
  Eigen::VectorXd gradT = Eigen::VectorXd::Ones(M);
  Eigen::Matrix3Xd gq(3, M - 1);
  Eigen::VectorXd gT(M);
  const double* gqData = gq.data();
  const double* gTData = gT.data();
  for (int rep = 0; rep < 3; ++rep) {
    m.setParameters(p.q, p.T);
    m.propagateGradient(gradC, gradT, gq, gT);
  }
  EXPECT_EQ(m.coefficients().data(), coeffData);
  EXPECT_EQ(m.durations().data(), durData);
  EXPECT_EQ(gq.data(), gqData);
  EXPECT_EQ(gT.data(), gTData);
  EXPECT_EQ(m.coefficients(), first);

  MincoS3 copy = m;
  auto p2 = p;
  p2.T *= 1.3;
  copy.setParameters(p2.q, p2.T);
  EXPECT_EQ(m.coefficients(), first);
  EXPECT_NE(copy.coefficients(), first);
  MincoS3 fresh = solved(p2);
  EXPECT_EQ(copy.coefficients(), fresh.coefficients());

  Eigen::Matrix3Xd wrongQ(3, 1);
  Eigen::VectorXd wrongT(2);
  m.propagateGradient(gradC, gradT, wrongQ, wrongT);
  EXPECT_EQ(wrongQ.cols(), M - 1);
  EXPECT_EQ(wrongT.size(), M);
}

TEST(Minco, ResetRejectsZeroPieces) {
  MincoS3 m;
  EXPECT_THROW(m.reset(gpa::traj::BoundaryState::Zero(), gpa::traj::BoundaryState::Zero(), 0),
               std::invalid_argument);
}

class MincoPieces : public ::testing::TestWithParam<int> {};

TEST_P(MincoPieces, SatisfiesConditionsAndGradientsMatchFiniteDifferences) {
  const int M = GetParam();
  const auto p = randomMincoProblem(M, 500u + static_cast<unsigned>(M));
  const auto traj = solved(p).trajectory();
  ASSERT_EQ(traj.pieceCount(), M);
  checkBoundaries(p, traj);
  checkWaypoints(p, traj);
  checkContinuity(traj);
  checkPropagatedGradient(p, 600u + static_cast<unsigned>(M));
}

INSTANTIATE_TEST_SUITE_P(PieceCounts, MincoPieces, ::testing::Values(1, 2, 3, 7, 20),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return "M" + std::to_string(info.param);
                         });
