// MINCO s = 3 (paper Sec. V-B; Wang et al., T-RO 2022): the banded optimality system
// M(T) c = r(q, head, tail), its band LU factorisation, the closed-form jerk energy and the
// adjoint gradient propagation.
#include "planner/traj/minco.hpp"

#include <algorithm>
#include <cassert>
#include <stdexcept>

namespace gpa::traj {

void MincoS3::reset(const BoundaryState& head, const BoundaryState& tail, int pieces) {
  if (pieces < 1) throw std::invalid_argument("MincoS3::reset: need at least one piece");
  pieces_ = pieces;
  dim_ = 6 * pieces;
  head_ = head;
  tail_ = tail;
  band_.assign(static_cast<size_t>(kBandWidth * dim_), 0.0);
  invDiag_.assign(static_cast<size_t>(dim_), 0.0);
  b_.setZero(dim_, 3);
  adj_.setZero(dim_, 3);
  T1_.resize(pieces);
  T2_.resize(pieces);
  T3_.resize(pieces);
  T4_.resize(pieces);
  T5_.resize(pieces);

  // Structural profile: assemble with T = 1 (every structural entry is then non-zero), read off
  // each row's first and last non-zero column, and propagate the fill of U: row i is updated by
  // every row k in [first_i, i), so last_i = max(last_i, last_k).
  T1_.setOnes();
  T2_.setOnes();
  T3_.setOnes();
  T4_.setOnes();
  T5_.setOnes();
  assembleMatrix();
  first_.assign(static_cast<size_t>(dim_), 0);
  last_.assign(static_cast<size_t>(dim_), 0);
  for (int i = 0; i < dim_; ++i) {
    int lo = i, hi = i;
    for (int j = std::max(0, i - kBandHalf); j <= std::min(dim_ - 1, i + kBandHalf); ++j) {
      if (band(i, j) != 0.0) {
        lo = std::min(lo, j);
        hi = std::max(hi, j);
      }
    }
    for (int k = lo; k < i; ++k) hi = std::max(hi, last_[static_cast<size_t>(k)]);
    assert(hi <= i + kBandHalf);
    first_[static_cast<size_t>(i)] = lo;
    last_[static_cast<size_t>(i)] = hi;
  }
  std::fill(band_.begin(), band_.end(), 0.0);
  T1_.setZero();
  T2_.setZero();
  T3_.setZero();
  T4_.setZero();
  T5_.setZero();
}

void MincoS3::setParameters(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& T) {
  assert(pieces_ >= 1 && q.cols() == pieces_ - 1 && T.size() == pieces_);
  for (int i = 0; i < pieces_; ++i) {
    const double t = T(i);
    T1_(i) = t;
    T2_(i) = t * t;
    T3_(i) = T2_(i) * t;
    T4_(i) = T3_(i) * t;
    T5_(i) = T4_(i) * t;
  }
  std::fill(band_.begin(), band_.end(), 0.0);
  assembleMatrix();

  // Right-hand side: head, waypoints (row 6i+5), tail; zero elsewhere.
  b_.setZero();
  b_.topRows<3>() = head_.transpose();
  for (int i = 0; i + 1 < pieces_; ++i) b_.row(6 * i + 5) = q.col(i).transpose();
  b_.bottomRows<3>() = tail_.transpose();

  factorize();
  solve(b_);
}

void MincoS3::assembleMatrix() {
  // Rows in GCOPTER's order (bandwidth 6). Head: p, v, a of piece 0 at t = 0.
  band(0, 0) = 1.0;
  band(1, 1) = 1.0;
  band(2, 2) = 2.0;

  // Junction i between pieces i and i+1 (rows 6i+3 .. 6i+8): jerk and snap continuity (MINCO's
  // optimality conditions for s = 3, T-RO 2022), p_i(T_i) = q_i, then continuity of p, v, a.
  for (int i = 0; i + 1 < pieces_; ++i) {
    const int r = 6 * i + 3;
    const int c = 6 * i;
    const double t1 = T1_(i), t2 = T2_(i), t3 = T3_(i), t4 = T4_(i), t5 = T5_(i);
    band(r, c + 3) = 6.0;
    band(r, c + 4) = 24.0 * t1;
    band(r, c + 5) = 60.0 * t2;
    band(r, c + 9) = -6.0;

    band(r + 1, c + 4) = 24.0;
    band(r + 1, c + 5) = 120.0 * t1;
    band(r + 1, c + 10) = -24.0;

    band(r + 2, c) = 1.0;
    band(r + 2, c + 1) = t1;
    band(r + 2, c + 2) = t2;
    band(r + 2, c + 3) = t3;
    band(r + 2, c + 4) = t4;
    band(r + 2, c + 5) = t5;

    band(r + 3, c) = 1.0;
    band(r + 3, c + 1) = t1;
    band(r + 3, c + 2) = t2;
    band(r + 3, c + 3) = t3;
    band(r + 3, c + 4) = t4;
    band(r + 3, c + 5) = t5;
    band(r + 3, c + 6) = -1.0;

    band(r + 4, c + 1) = 1.0;
    band(r + 4, c + 2) = 2.0 * t1;
    band(r + 4, c + 3) = 3.0 * t2;
    band(r + 4, c + 4) = 4.0 * t3;
    band(r + 4, c + 5) = 5.0 * t4;
    band(r + 4, c + 7) = -1.0;

    band(r + 5, c + 2) = 2.0;
    band(r + 5, c + 3) = 6.0 * t1;
    band(r + 5, c + 4) = 12.0 * t2;
    band(r + 5, c + 5) = 20.0 * t3;
    band(r + 5, c + 8) = -2.0;
  }

  // Tail: p, v, a of the last piece at T_{M-1}.
  {
    const int r = dim_ - 3;
    const int c = dim_ - 6;
    const int i = pieces_ - 1;
    const double t1 = T1_(i), t2 = T2_(i), t3 = T3_(i), t4 = T4_(i), t5 = T5_(i);
    band(r, c) = 1.0;
    band(r, c + 1) = t1;
    band(r, c + 2) = t2;
    band(r, c + 3) = t3;
    band(r, c + 4) = t4;
    band(r, c + 5) = t5;

    band(r + 1, c + 1) = 1.0;
    band(r + 1, c + 2) = 2.0 * t1;
    band(r + 1, c + 3) = 3.0 * t2;
    band(r + 1, c + 4) = 4.0 * t3;
    band(r + 1, c + 5) = 5.0 * t4;

    band(r + 2, c + 2) = 2.0;
    band(r + 2, c + 3) = 6.0 * t1;
    band(r + 2, c + 4) = 12.0 * t2;
    band(r + 2, c + 5) = 20.0 * t3;
  }
}

// Band LU without pivoting (Golub & Van Loan, Matrix Computations, Sec. 4.3); no fill leaves the
// band. Rows have only 4-7 non-zeros, so zero multipliers are skipped. Away from the last rows
// the loops have the fixed length 6, which the compiler unrolls.
void MincoS3::factorize() {
  const int n = dim_;
  double* a = band_.data();
  auto eliminate = [a](int k, int reach, double inv) {
    const double* rowK = a + k * kBandWidth + kBandHalf;  // rowK[e] = A(k, k + e)
    for (int d = 1; d <= reach; ++d) {
      double* rowI = a + (k + d) * kBandWidth + kBandHalf;  // rowI[e] = A(k + d, k + d + e)
      if (rowI[-d] == 0.0) continue;
      const double l = rowI[-d] * inv;
      rowI[-d] = l;
      for (int e = 1; e <= reach; ++e) rowI[e - d] -= l * rowK[e];
    }
  };
  for (int k = 0; k < n; ++k) {
    const double inv = 1.0 / a[k * kBandWidth + kBandHalf];
    invDiag_[static_cast<size_t>(k)] = inv;
    if (k + kBandHalf < n) {
      eliminate(k, kBandHalf, inv);
    } else {
      eliminate(k, n - 1 - k, inv);
    }
  }
}

void MincoS3::solve(Eigen::MatrixX3d& x) const {
  const int n = dim_;
  double* x0 = x.col(0).data();
  double* x1 = x.col(1).data();
  double* x2 = x.col(2).data();
  const double* a = band_.data();
  // L y = rhs (unit lower).
  for (int i = 0; i < n; ++i) {
    const double* rowI = a + i * kBandWidth + kBandHalf;
    double s0 = x0[i], s1 = x1[i], s2 = x2[i];
    for (int j = first_[static_cast<size_t>(i)]; j < i; ++j) {
      const double l = rowI[j - i];
      s0 -= l * x0[j];
      s1 -= l * x1[j];
      s2 -= l * x2[j];
    }
    x0[i] = s0;
    x1[i] = s1;
    x2[i] = s2;
  }
  // U x = y.
  for (int i = n - 1; i >= 0; --i) {
    const double* rowI = a + i * kBandWidth + kBandHalf;
    double s0 = x0[i], s1 = x1[i], s2 = x2[i];
    const int jEnd = last_[static_cast<size_t>(i)];
    for (int j = i + 1; j <= jEnd; ++j) {
      const double u = rowI[j - i];
      s0 -= u * x0[j];
      s1 -= u * x1[j];
      s2 -= u * x2[j];
    }
    const double inv = invDiag_[static_cast<size_t>(i)];
    x0[i] = s0 * inv;
    x1[i] = s1 * inv;
    x2[i] = s2 * inv;
  }
}

// M^T = U^T L^T: forward with U^T, then backward with L^T, both reading the factors row by row.
void MincoS3::solveAdjoint(Eigen::MatrixX3d& x) const {
  const int n = dim_;
  double* x0 = x.col(0).data();
  double* x1 = x.col(1).data();
  double* x2 = x.col(2).data();
  const double* a = band_.data();
  for (int i = 0; i < n; ++i) {
    const double* rowI = a + i * kBandWidth + kBandHalf;
    const double inv = invDiag_[static_cast<size_t>(i)];
    const double z0 = x0[i] * inv, z1 = x1[i] * inv, z2 = x2[i] * inv;
    x0[i] = z0;
    x1[i] = z1;
    x2[i] = z2;
    const int jEnd = last_[static_cast<size_t>(i)];
    for (int j = i + 1; j <= jEnd; ++j) {
      const double u = rowI[j - i];
      x0[j] -= u * z0;
      x1[j] -= u * z1;
      x2[j] -= u * z2;
    }
  }
  for (int i = n - 1; i > 0; --i) {
    const double* rowI = a + i * kBandWidth + kBandHalf;
    const double g0 = x0[i], g1 = x1[i], g2 = x2[i];
    for (int j = first_[static_cast<size_t>(i)]; j < i; ++j) {
      const double l = rowI[j - i];
      x0[j] -= l * g0;
      x1[j] -= l * g1;
      x2[j] -= l * g2;
    }
  }
}

// J_e = sum_i int_0^T_i |6 c3 + 24 c4 t + 60 c5 t^2|^2 dt (paper Sec. V-B, the MINCO control
// effort for s = 3), c_k = row k of block i, integrated in closed form.
double MincoS3::energy() const {
  double total = 0.0;
  for (int i = 0; i < pieces_; ++i) {
    const auto c3 = b_.row(6 * i + 3);
    const auto c4 = b_.row(6 * i + 4);
    const auto c5 = b_.row(6 * i + 5);
    total += 36.0 * c3.squaredNorm() * T1_(i) + 144.0 * c3.dot(c4) * T2_(i) +
             (192.0 * c4.squaredNorm() + 240.0 * c3.dot(c5)) * T3_(i) +
             720.0 * c4.dot(c5) * T4_(i) + 720.0 * c5.squaredNorm() * T5_(i);
  }
  return total;
}

void MincoS3::addEnergyGradient(Eigen::MatrixX3d& gradC, Eigen::VectorXd& gradT) const {
  assert(gradC.rows() == dim_ && gradT.size() == pieces_);
  for (int i = 0; i < pieces_; ++i) {
    const auto c3 = b_.row(6 * i + 3);
    const auto c4 = b_.row(6 * i + 4);
    const auto c5 = b_.row(6 * i + 5);
    gradC.row(6 * i + 3) += 72.0 * T1_(i) * c3 + 144.0 * T2_(i) * c4 + 240.0 * T3_(i) * c5;
    gradC.row(6 * i + 4) += 144.0 * T2_(i) * c3 + 384.0 * T3_(i) * c4 + 720.0 * T4_(i) * c5;
    gradC.row(6 * i + 5) += 240.0 * T3_(i) * c3 + 720.0 * T4_(i) * c4 + 1440.0 * T5_(i) * c5;
    // dJ_i/dT_i is the integrand at t = T_i: |jerk_i(T_i)|^2.
    gradT(i) += (6.0 * c3 + 24.0 * T1_(i) * c4 + 60.0 * T2_(i) * c5).squaredNorm();
  }
}

// The differentiable layer (paper Sec. V-B, T-RO 2022): with M^T G = dK/dc, dK/dq_i = G row of the
// waypoint constraint and dK/dT_i = explicit - <G, (dM/dT_i) c>, where (dM/dT_i) c is nonzero only
// in the rows that evaluate piece i at T_i.
void MincoS3::propagateGradient(const Eigen::MatrixX3d& gradC, const Eigen::VectorXd& gradT,
                                Eigen::Matrix3Xd& gradQ, Eigen::VectorXd& gradTotalT) {
  assert(gradC.rows() == dim_ && gradT.size() == pieces_);
  adj_ = gradC;
  solveAdjoint(adj_);
  if (gradQ.cols() != pieces_ - 1) gradQ.resize(3, pieces_ - 1);
  if (gradTotalT.size() != pieces_) gradTotalT.resize(pieces_);

  using Block = Eigen::Matrix<double, 6, 3>;
  for (int i = 0; i + 1 < pieces_; ++i) {
    gradQ.col(i) = adj_.row(6 * i + 5).transpose();
    const Block c = b_.middleRows<6>(6 * i);
    const double t1 = T1_(i), t2 = T2_(i), t3 = T3_(i), t4 = T4_(i);
    Block dMc;  // d/dT_i of rows 6i+3 .. 6i+8 applied to c
    dMc.row(0) = 24.0 * c.row(4) + 120.0 * t1 * c.row(5);  // snap
    dMc.row(1) = 120.0 * c.row(5);                         // crackle
    dMc.row(2) = c.row(1) + 2.0 * t1 * c.row(2) + 3.0 * t2 * c.row(3) + 4.0 * t3 * c.row(4) +
                 5.0 * t4 * c.row(5);  // velocity
    dMc.row(3) = dMc.row(2);
    dMc.row(4) = 2.0 * c.row(2) + 6.0 * t1 * c.row(3) + 12.0 * t2 * c.row(4) +
                 20.0 * t3 * c.row(5);                                          // acceleration
    dMc.row(5) = 6.0 * c.row(3) + 24.0 * t1 * c.row(4) + 60.0 * t2 * c.row(5);  // jerk
    gradTotalT(i) = gradT(i) - adj_.middleRows<6>(6 * i + 3).cwiseProduct(dMc).sum();
  }
  {
    const int i = pieces_ - 1;
    const Block c = b_.middleRows<6>(6 * i);
    const double t1 = T1_(i), t2 = T2_(i), t3 = T3_(i), t4 = T4_(i);
    Eigen::Matrix3d dMc;  // tail rows: velocity, acceleration, jerk at T_{M-1}
    dMc.row(0) = c.row(1) + 2.0 * t1 * c.row(2) + 3.0 * t2 * c.row(3) + 4.0 * t3 * c.row(4) +
                 5.0 * t4 * c.row(5);
    dMc.row(1) = 2.0 * c.row(2) + 6.0 * t1 * c.row(3) + 12.0 * t2 * c.row(4) + 20.0 * t3 * c.row(5);
    dMc.row(2) = 6.0 * c.row(3) + 24.0 * t1 * c.row(4) + 60.0 * t2 * c.row(5);
    gradTotalT(i) = gradT(i) - adj_.bottomRows<3>().cwiseProduct(dMc).sum();
  }
}

Trajectory MincoS3::trajectory() const {
  std::vector<Piece> pieces(static_cast<size_t>(pieces_));
  for (int i = 0; i < pieces_; ++i) {
    pieces[static_cast<size_t>(i)].duration = T1_(i);
    pieces[static_cast<size_t>(i)].coeffs = b_.middleRows<6>(6 * i);
  }
  return Trajectory(std::move(pieces));
}

}  // namespace gpa::traj
