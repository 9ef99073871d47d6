// MINCO with s = 3 (minimum jerk), paper Sec. V-B, after Wang et al., "Geometrically Constrained
// Trajectory Optimization for Multicopters" (T-RO 2022). Written here: no packaged library offers
// it. From head and tail states (p, v, a), M-1 inner waypoints q and M durations T it computes the
// coefficients c = M(q, T) of the unique minimum-jerk quintic spline in O(M) through a banded
// factorisation (bandwidth 6, LU without pivoting), the control effort J_e in closed form, and
// the "differentiable layer": one adjoint band solve turns dK/dc and dK/dT into dK/dq and dK/dT.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/traj/polynomial_trajectory.hpp"

namespace gpa::traj {

// Boundary state: columns are position, velocity, acceleration.
using BoundaryState = Eigen::Matrix3d;

class MincoS3 {
 public:
  // Fixes head, tail and the number of pieces M >= 1 and allocates every buffer; no allocation
  // happens in setParameters / propagateGradient afterwards.
  void reset(const BoundaryState& head, const BoundaryState& tail, int pieces);

  // q: 3 x (M-1) inner waypoints; T: M positive durations. Computes the coefficients.
  void setParameters(const Eigen::Matrix3Xd& q, const Eigen::VectorXd& T);

  int pieceCount() const { return pieces_; }
  // 6M x 3: block i (rows 6i..6i+5) holds piece i's coefficients in ascending powers.
  const Eigen::MatrixX3d& coefficients() const { return b_; }
  const Eigen::VectorXd& durations() const { return T1_; }

  // J_e = sum_i int_0^{T_i} |p_i'''(t)|^2 dt in closed form.
  double energy() const;
  // Adds dJ_e/dc (6M x 3) and the explicit dJ_e/dT (M) to the given accumulators.
  void addEnergyGradient(Eigen::MatrixX3d& gradC, Eigen::VectorXd& gradT) const;

  // Given dK/dc (treating c as free) and the explicit dK/dT, returns the total gradients of
  // K(c(q, T), T) with respect to q (3 x (M-1)) and T (M). O(M): one transposed band solve.
  void propagateGradient(const Eigen::MatrixX3d& gradC, const Eigen::VectorXd& gradT,
                         Eigen::Matrix3Xd& gradQ, Eigen::VectorXd& gradTotalT);

  Trajectory trajectory() const;

 private:
  // The 6M x 6M system matrix has bandwidth 6 on each side; it is stored row by row, 13 entries
  // per row: A(i, j) lives at band_[i * kBandWidth + (j - i + kBandHalf)] for |i - j| <= 6.
  // After factorize() it holds L (unit diagonal, below) and U (on and above the diagonal).
  static constexpr int kBandHalf = 6;
  static constexpr int kBandWidth = 2 * kBandHalf + 1;

  double& band(int i, int j) {
    return band_[static_cast<size_t>(i * kBandWidth + j - i + kBandHalf)];
  }
  double band(int i, int j) const {
    return band_[static_cast<size_t>(i * kBandWidth + j - i + kBandHalf)];
  }
  void assembleMatrix();                         // M(T) into a zeroed band, from T1_..T5_
  void factorize();                              // in-place band LU, no pivoting
  void solve(Eigen::MatrixX3d& x) const;         // M x = rhs, rhs given in x
  void solveAdjoint(Eigen::MatrixX3d& x) const;  // M^T x = rhs, rhs given in x

  int pieces_ = 0;
  int dim_ = 0;  // 6M
  BoundaryState head_ = BoundaryState::Zero();
  BoundaryState tail_ = BoundaryState::Zero();
  std::vector<double> band_;     // kBandWidth * dim_
  std::vector<double> invDiag_;  // 1 / U(i, i)
  // Sparsity profile of the factors, fixed by the row order (computed in reset): row i of L is
  // zero left of column first_[i]; row i of U is zero right of column last_[i]. The solves use it;
  // the factorisation skips zero multipliers instead (fixed-length loops were faster there).
  std::vector<int> first_, last_;
  Eigen::MatrixX3d b_;                      // coefficients, 6M x 3
  Eigen::MatrixX3d adj_;                    // adjoint solution G of M^T G = dK/dc, 6M x 3
  Eigen::VectorXd T1_, T2_, T3_, T4_, T5_;  // powers of the durations
};

}  // namespace gpa::traj
