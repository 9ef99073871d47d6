// Piecewise-polynomial trajectory: quintic pieces in local time (the MINCO s = 3 output, paper
// Sec. V-B). Coefficients are stored in ascending powers, one column per axis:
//   p_i(t) = c_i^T beta(t),  beta(t) = [1, t, t^2, t^3, t^4, t^5]^T,  t in [0, T_i].
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cassert>
#include <utility>
#include <vector>

namespace gpa::traj {

inline constexpr int kPolyOrder = 5;  // quintic pieces
inline constexpr int kCoeffsPerPiece = kPolyOrder + 1;
using CoeffBlock = Eigen::Matrix<double, kCoeffsPerPiece, 3>;  // rows: t^0..t^5; cols: x, y, z
using PowerBasis = Eigen::Matrix<double, kCoeffsPerPiece, 1>;

// d^n/dt^n of beta(t) = [1, t, ..., t^5]; n in 0..5.
inline PowerBasis basisDerivative(double t, int n) {
  PowerBasis b = PowerBasis::Zero();
  for (int k = n; k < kCoeffsPerPiece; ++k) {
    double factor = 1.0;
    for (int m = 0; m < n; ++m) factor *= static_cast<double>(k - m);
    double power = 1.0;
    for (int m = 0; m < k - n; ++m) power *= t;
    b(k) = factor * power;
  }
  return b;
}

// The n-th derivatives (n = 0..4) of beta at t, as the columns of a 6x5 matrix; cheaper than five
// calls to basisDerivative because the powers of t are computed once.
inline Eigen::Matrix<double, kCoeffsPerPiece, 5> basisDerivatives(double t) {
  const double t2 = t * t, t3 = t2 * t, t4 = t3 * t, t5 = t4 * t;
  Eigen::Matrix<double, kCoeffsPerPiece, 5> B;
  B.col(0) << 1.0, t, t2, t3, t4, t5;
  B.col(1) << 0.0, 1.0, 2.0 * t, 3.0 * t2, 4.0 * t3, 5.0 * t4;
  B.col(2) << 0.0, 0.0, 2.0, 6.0 * t, 12.0 * t2, 20.0 * t3;
  B.col(3) << 0.0, 0.0, 0.0, 6.0, 24.0 * t, 60.0 * t2;
  B.col(4) << 0.0, 0.0, 0.0, 0.0, 24.0, 120.0 * t;
  return B;
}

// One quintic piece of duration T in local time.
struct Piece {
  double duration = 0.0;
  CoeffBlock coeffs = CoeffBlock::Zero();

  // The n-th time derivative (n = 0 position, 1 velocity, 2 acceleration, 3 jerk, 4 snap).
  Eigen::Vector3d derivative(double t, int n) const {
    return coeffs.transpose() * basisDerivative(t, n);
  }
  Eigen::Vector3d position(double t) const { return derivative(t, 0); }
  Eigen::Vector3d velocity(double t) const { return derivative(t, 1); }
  Eigen::Vector3d acceleration(double t) const { return derivative(t, 2); }
  Eigen::Vector3d jerk(double t) const { return derivative(t, 3); }
};

// A trajectory of consecutive pieces; global time runs from 0 to duration().
class Trajectory {
 public:
  Trajectory() = default;
  explicit Trajectory(std::vector<Piece> pieces) : pieces_(std::move(pieces)) {}

  int pieceCount() const { return static_cast<int>(pieces_.size()); }
  const Piece& piece(int i) const { return pieces_[static_cast<size_t>(i)]; }
  const std::vector<Piece>& pieces() const { return pieces_; }
  bool empty() const { return pieces_.empty(); }

  double duration() const {
    double total = 0.0;
    for (const Piece& p : pieces_) total += p.duration;
    return total;
  }

  // Piece index and local time for global time t, clamped to [0, duration()].
  std::pair<int, double> locate(double t) const {
    assert(!pieces_.empty());
    if (t <= 0.0) return {0, 0.0};
    for (int i = 0; i < pieceCount(); ++i) {
      const double T = pieces_[static_cast<size_t>(i)].duration;
      if (t <= T || i + 1 == pieceCount()) return {i, std::min(t, T)};
      t -= T;
    }
    return {pieceCount() - 1, pieces_.back().duration};
  }

  Eigen::Vector3d derivative(double t, int n) const {
    const auto [i, local] = locate(t);
    return piece(i).derivative(local, n);
  }
  Eigen::Vector3d position(double t) const { return derivative(t, 0); }
  Eigen::Vector3d velocity(double t) const { return derivative(t, 1); }
  Eigen::Vector3d acceleration(double t) const { return derivative(t, 2); }
  Eigen::Vector3d jerk(double t) const { return derivative(t, 3); }

  // Positions at t = 0, dt, 2 dt, ... and always the final point.
  std::vector<Eigen::Vector3d> samplePositions(double dt) const {
    std::vector<Eigen::Vector3d> out;
    if (pieces_.empty() || !(dt > 0.0)) return out;
    const double total = duration();
    for (double t = 0.0; t < total; t += dt) out.push_back(position(t));
    out.push_back(position(total));
    return out;
  }

 private:
  std::vector<Piece> pieces_;
};

}  // namespace gpa::traj
