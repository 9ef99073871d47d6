// Two independent references for MINCO s = 3 (paper Sec. V-B), both dense and deliberately naive:
//  (a) denseMincoCoefficients: the MINCO optimality system (head, per junction jerk/snap
//      continuity, waypoint, p/v/a continuity, tail) assembled condition by condition into a
//      dense matrix and solved with partial-pivoting LU;
//  (b) kktMinimumJerkCoefficients: the QP "minimise sum_i int |p_i'''|^2 subject to head/tail
//      p, v, a, p_i(T_i) = q_i and C2 continuity" solved through its dense KKT system, with the
//      Hessian from exact integrals of the basis products. Its optimality conditions imply jerk
//      and snap continuity, so it is the same unique spline without assuming them.
// Coefficients are 6M x 3, block i = piece i in ascending powers of local time.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <random>

namespace gpa::test {

// A random, seeded MINCO problem: waypoints a random walk with steps in a +-2 m cube, durations in
// [0.3, 3] s, non-zero head/tail velocity and acceleration.
struct MincoProblem {
  Eigen::Matrix3d head, tail;
  Eigen::Matrix3Xd q;
  Eigen::VectorXd T;
};

inline MincoProblem randomMincoProblem(int M, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), dur(0.3, 3.0);
  auto vec = [&](double scale) -> Eigen::Vector3d {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) v(k) = scale * unit(rng);  // fixed draw order
    return v;
  };
  MincoProblem p;
  p.head.col(0) = vec(5.0);
  p.head.col(1) = vec(2.0);
  p.head.col(2) = vec(3.0);
  p.q.resize(3, M - 1);
  Eigen::Vector3d last = p.head.col(0);
  for (int i = 0; i + 1 < M; ++i) {
    last += vec(2.0);
    p.q.col(i) = last;
  }
  p.tail.col(0) = last + vec(2.0);
  p.tail.col(1) = vec(2.0);
  p.tail.col(2) = vec(3.0);
  p.T.resize(M);
  for (int i = 0; i < M; ++i) p.T(i) = dur(rng);
  return p;
}

// d^n/dt^n of t^k at t (own implementation; independent of planner/traj).
inline double powerDerivative(int k, int n, double t) {
  if (n > k) return 0.0;
  double value = 1.0;
  for (int m = 0; m < n; ++m) value *= static_cast<double>(k - m);
  for (int m = 0; m < k - n; ++m) value *= t;
  return value;
}

struct DenseMincoSystem {
  Eigen::MatrixXd A;
  Eigen::MatrixX3d rhs;
};

// Assembles the 6M x 6M MINCO system in GCOPTER's row order.
inline DenseMincoSystem assembleDenseMinco(const Eigen::Matrix3d& head, const Eigen::Matrix3d& tail,
                                           const Eigen::Matrix3Xd& q, const Eigen::VectorXd& T) {
  const int M = static_cast<int>(T.size());
  const int n = 6 * M;
  DenseMincoSystem sys{Eigen::MatrixXd::Zero(n, n), Eigen::MatrixX3d::Zero(n, 3)};
  int row = 0;
  // d-th derivative of piece `piece` at local time t, with coefficient `sign`, into row `r`.
  auto addDerivative = [&](int r, int piece, int d, double t, double sign) {
    for (int k = 0; k < 6; ++k) sys.A(r, 6 * piece + k) += sign * powerDerivative(k, d, t);
  };
  for (int d = 0; d < 3; ++d) {
    addDerivative(row, 0, d, 0.0, 1.0);
    sys.rhs.row(row++) = head.col(d).transpose();
  }
  for (int i = 0; i + 1 < M; ++i) {
    for (int d : {3, 4}) {  // jerk, snap continuity
      addDerivative(row, i, d, T(i), 1.0);
      addDerivative(row, i + 1, d, 0.0, -1.0);
      ++row;
    }
    addDerivative(row, i, 0, T(i), 1.0);  // waypoint
    sys.rhs.row(row++) = q.col(i).transpose();
    for (int d : {0, 1, 2}) {  // position, velocity, acceleration continuity
      addDerivative(row, i, d, T(i), 1.0);
      addDerivative(row, i + 1, d, 0.0, -1.0);
      ++row;
    }
  }
  for (int d = 0; d < 3; ++d) {
    addDerivative(row, M - 1, d, T(M - 1), 1.0);
    sys.rhs.row(row++) = tail.col(d).transpose();
  }
  return sys;
}

inline Eigen::MatrixX3d denseMincoCoefficients(const Eigen::Matrix3d& head,
                                               const Eigen::Matrix3d& tail,
                                               const Eigen::Matrix3Xd& q,
                                               const Eigen::VectorXd& T) {
  const DenseMincoSystem sys = assembleDenseMinco(head, tail, q, T);
  return Eigen::PartialPivLU<Eigen::MatrixXd>(sys.A).solve(sys.rhs);
}

// H_i(k, l) = int_0^T (t^k)''' (t^l)''' dt, the 6x6 jerk-energy Hessian block of one piece.
inline Eigen::Matrix<double, 6, 6> jerkGram(double T) {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  for (int k = 3; k < 6; ++k) {
    for (int l = 3; l < 6; ++l) {
      const double fk = k * (k - 1) * (k - 2), fl = l * (l - 1) * (l - 2);
      const int power = k + l - 5;  // integral of t^(k-3+l-3)
      H(k, l) = fk * fl * std::pow(T, power) / power;
    }
  }
  return H;
}

// Sum over axes of c^T H c, i.e. the jerk energy of coefficients c.
inline double jerkEnergyFromGram(const Eigen::MatrixX3d& c, const Eigen::VectorXd& T) {
  double total = 0.0;
  for (int i = 0; i < T.size(); ++i) {
    const Eigen::Matrix<double, 6, 3> block = c.middleRows<6>(6 * i);
    total += (block.transpose() * jerkGram(T(i)) * block).trace();
  }
  return total;
}

// KKT of min c^T H c s.t. A c = b: [2H A^T; A 0][c; lambda] = [0; b], one column per axis.
inline Eigen::MatrixX3d kktMinimumJerkCoefficients(const Eigen::Matrix3d& head,
                                                   const Eigen::Matrix3d& tail,
                                                   const Eigen::Matrix3Xd& q,
                                                   const Eigen::VectorXd& T) {
  const int M = static_cast<int>(T.size());
  const int nVar = 6 * M;
  const int nCon = 3 + 4 * (M - 1) + 3;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(nCon, nVar);
  Eigen::MatrixX3d b = Eigen::MatrixX3d::Zero(nCon, 3);
  int row = 0;
  auto addDerivative = [&](int r, int piece, int d, double t, double sign) {
    for (int k = 0; k < 6; ++k) A(r, 6 * piece + k) += sign * powerDerivative(k, d, t);
  };
  for (int d = 0; d < 3; ++d) {
    addDerivative(row, 0, d, 0.0, 1.0);
    b.row(row++) = head.col(d).transpose();
  }
  for (int i = 0; i + 1 < M; ++i) {
    addDerivative(row, i, 0, T(i), 1.0);
    b.row(row++) = q.col(i).transpose();
    for (int d = 0; d < 3; ++d) {  // C2 continuity only
      addDerivative(row, i, d, T(i), 1.0);
      addDerivative(row, i + 1, d, 0.0, -1.0);
      ++row;
    }
  }
  for (int d = 0; d < 3; ++d) {
    addDerivative(row, M - 1, d, T(M - 1), 1.0);
    b.row(row++) = tail.col(d).transpose();
  }

  const int n = nVar + nCon;
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < M; ++i) K.block<6, 6>(6 * i, 6 * i) = 2.0 * jerkGram(T(i));
  K.topRightCorner(nVar, nCon) = A.transpose();
  K.bottomLeftCorner(nCon, nVar) = A;
  Eigen::MatrixX3d rhs = Eigen::MatrixX3d::Zero(n, 3);
  rhs.bottomRows(nCon) = b;
  const Eigen::MatrixX3d sol = Eigen::FullPivLU<Eigen::MatrixXd>(K).solve(rhs);
  return sol.topRows(nVar);
}

}  // namespace gpa::test
