// Constraint points (paper Sec. V-B): p_{i,j} = p_i((j / kappa) T_i), j = 0..kappa, on every
// piece, with their derivatives and trapezoidal quadrature weights omega_j T_i / kappa (Eq. 10).
// The sampled penalties read the points and write gradients with respect to each point's
// position, velocity, acceleration, jerk, quadrature weight and absolute time; one pass
// (propagate) then applies the chain rule of Eqs. 11-12 and 17 to the coefficients c and the
// durations T. Terms indexed by absolute time push their gradient onto all earlier durations.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace gpa::traj {

struct ConstraintPoint {
  int piece = 0;
  int j = 0;
  double alpha = 0.0;         // j / kappa: local time is alpha * T_i
  double t_local = 0.0;       // alpha * T_i
  double t_abs = 0.0;         // sum_{k<i} T_k + t_local
  double weight = 0.0;        // omega_j T_i / kappa, omega = (1/2, 1, ..., 1, 1/2)
  double weight_per_T = 0.0;  // d weight / d T_i = omega_j / kappa
  Eigen::Vector3d pos, vel, acc, jerk, snap;
};

// dK/d(quantity) of one constraint point, accumulated by the penalties.
struct ConstraintPointGradient {
  Eigen::Vector3d pos = Eigen::Vector3d::Zero();
  Eigen::Vector3d vel = Eigen::Vector3d::Zero();
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();
  double weight = 0.0;  // dK / d(quadrature weight)
  double t_abs = 0.0;   // dK / d(absolute time), explicit dependence only
};

class ConstraintPoints {
 public:
  // Samples kappa + 1 points on each piece of the coefficients (6M x 3, ascending powers).
  void sample(const Eigen::MatrixX3d& coeffs, const Eigen::VectorXd& T, int kappa);

  int kappa() const { return kappa_; }
  int pieceCount() const { return pieces_; }
  const std::vector<ConstraintPoint>& points() const { return points_; }
  std::vector<ConstraintPointGradient>& gradients() { return grads_; }
  const std::vector<ConstraintPointGradient>& gradients() const { return grads_; }
  // Index of point (piece i, sample j).
  int index(int i, int j) const { return i * (kappa_ + 1) + j; }

  // Adds the chain rule of the accumulated point gradients to dK/dc (6M x 3) and dK/dT (M).
  void propagate(Eigen::MatrixX3d& gradC, Eigen::VectorXd& gradT) const;

 private:
  int kappa_ = 0;
  int pieces_ = 0;
  std::vector<ConstraintPoint> points_;
  std::vector<ConstraintPointGradient> grads_;
  // The basis derivatives beta^(0..3) at each point, kept from sample() for propagate().
  std::vector<Eigen::Matrix<double, 6, 4>> basis_;
};

}  // namespace gpa::traj
