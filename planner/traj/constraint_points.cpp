#include "planner/traj/constraint_points.hpp"

#include "planner/traj/polynomial_trajectory.hpp"

namespace gpa::traj {

void ConstraintPoints::sample(const Eigen::MatrixX3d& coeffs, const Eigen::VectorXd& T, int kappa) {
  kappa_ = kappa;
  pieces_ = static_cast<int>(T.size());
  const size_t count = static_cast<size_t>(pieces_) * static_cast<size_t>(kappa + 1);
  points_.resize(count);
  grads_.assign(count, ConstraintPointGradient{});
  basis_.resize(count);
  double start = 0.0;
  for (int i = 0; i < pieces_; ++i) {
    const auto c = coeffs.block<kCoeffsPerPiece, 3>(kCoeffsPerPiece * i, 0);
    for (int j = 0; j <= kappa; ++j) {
      ConstraintPoint& p = points_[static_cast<size_t>(index(i, j))];
      const double omega = (j == 0 || j == kappa) ? 0.5 : 1.0;
      p.piece = i;
      p.j = j;
      p.alpha = static_cast<double>(j) / kappa;
      p.t_local = p.alpha * T(i);
      p.t_abs = start + p.t_local;
      p.weight_per_T = omega / kappa;
      p.weight = p.weight_per_T * T(i);
      const Eigen::Matrix<double, kCoeffsPerPiece, 5> B = basisDerivatives(p.t_local);
      const Eigen::Matrix<double, 3, 5> D = c.transpose() * B;
      basis_[static_cast<size_t>(index(i, j))] = B.leftCols<4>();
      p.pos = D.col(0);
      p.vel = D.col(1);
      p.acc = D.col(2);
      p.jerk = D.col(3);
      p.snap = D.col(4);
    }
    start += T(i);
  }
}

void ConstraintPoints::propagate(Eigen::MatrixX3d& gradC, Eigen::VectorXd& gradT) const {
  // Absolute-time gradients of later pieces flow onto every earlier duration: accumulate them
  // from the last piece backwards.
  double later_time_grad = 0.0;
  for (int i = pieces_ - 1; i >= 0; --i) {
    double piece_time_grad = 0.0;
    Eigen::Matrix<double, kCoeffsPerPiece, 3> gc =
        Eigen::Matrix<double, kCoeffsPerPiece, 3>::Zero();
    double gT = 0.0;
    for (int j = 0; j <= kappa_; ++j) {
      const size_t k = static_cast<size_t>(index(i, j));
      const ConstraintPoint& p = points_[k];
      const ConstraintPointGradient& g = grads_[k];
      const Eigen::Matrix<double, kCoeffsPerPiece, 4>& B = basis_[k];
      // Eq. 11 / 17: d/dc_i of p^(n)(t) is beta^(n)(t).
      gc.noalias() += B.col(0) * g.pos.transpose() + B.col(1) * g.vel.transpose() +
                      B.col(2) * g.acc.transpose() + B.col(3) * g.jerk.transpose();
      // Eq. 12 / 17: the sample moves with T_i (t = alpha T_i) and the weight scales with T_i.
      gT +=
          p.alpha * (g.pos.dot(p.vel) + g.vel.dot(p.acc) + g.acc.dot(p.jerk) + g.jerk.dot(p.snap)) +
          g.weight * p.weight_per_T + g.t_abs * p.alpha;
      piece_time_grad += g.t_abs;
    }
    gradC.block<kCoeffsPerPiece, 3>(kCoeffsPerPiece * i, 0) += gc;
    gradT(i) += gT + later_time_grad;
    later_time_grad += piece_time_grad;
  }
}

}  // namespace gpa::traj
