#include "planner/traj/uniform_bspline.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <Eigen/SparseQR>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gpa::traj {
namespace {

// The uniform cubic B-spline's basis matrix (header comment).
Eigen::Matrix4d basisMatrix() {
  Eigen::Matrix4d m;
  m << 1, 4, 1, 0,  //
      -3, 0, 3, 0,  //
      3, -6, 3, 0,  //
      -1, 3, -3, 1;
  return m / 6.0;
}

}  // namespace

UniformBspline::UniformBspline(std::vector<Eigen::Vector3d> control_points, double knot_span)
    : q_(std::move(control_points)), ts_(knot_span) {
  if (q_.size() < 4)
    throw std::invalid_argument("uniform B-spline: " + std::to_string(q_.size()) +
                                " control points, at least 4 needed");
  if (!(std::isfinite(ts_) && ts_ > 0.0))
    throw std::invalid_argument("uniform B-spline: the knot span must be positive");
  for (std::size_t i = 0; i < q_.size(); ++i) {
    if (!q_[i].allFinite())
      throw std::invalid_argument("uniform B-spline: control point " + std::to_string(i) +
                                  " is not finite");
  }
}

Eigen::Vector3d UniformBspline::derivative(double t, int n) const {
  const int segments = segmentCount();
  const double s = std::clamp(t / ts_, 0.0, static_cast<double>(segments));
  const int i = std::min(static_cast<int>(std::floor(s)), segments - 1);
  const double u = s - i;
  Eigen::Vector4d du = Eigen::Vector4d::Zero();  // d^n/du^n of [1 u u^2 u^3]
  switch (n) {
    case 0:
      du << 1.0, u, u * u, u * u * u;
      break;
    case 1:
      du << 0.0, 1.0, 2.0 * u, 3.0 * u * u;
      break;
    case 2:
      du << 0.0, 0.0, 2.0, 6.0 * u;
      break;
    case 3:
      du << 0.0, 0.0, 0.0, 6.0;
      break;
    default:
      throw std::invalid_argument("uniform B-spline: derivative order beyond 3");
  }
  const Eigen::Vector4d w = basisMatrix().transpose() * du;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int k = 0; k < 4; ++k) p += w(k) * q_[static_cast<std::size_t>(i + k)];
  return p / std::pow(ts_, n);
}

std::vector<Eigen::Vector3d> UniformBspline::velocityPoints() const {
  std::vector<Eigen::Vector3d> v;
  for (std::size_t i = 0; i + 1 < q_.size(); ++i) v.push_back((q_[i + 1] - q_[i]) / ts_);
  return v;
}

std::vector<Eigen::Vector3d> UniformBspline::accelerationPoints() const {
  const std::vector<Eigen::Vector3d> v = velocityPoints();
  std::vector<Eigen::Vector3d> a;
  for (std::size_t i = 0; i + 1 < v.size(); ++i) a.push_back((v[i + 1] - v[i]) / ts_);
  return a;
}

Trajectory UniformBspline::toTrajectory() const {
  const Eigen::Matrix4d m = basisMatrix();
  std::vector<Piece> pieces;
  for (int i = 0; i < segmentCount(); ++i) {
    Eigen::Matrix<double, 4, 3> points;
    for (int k = 0; k < 4; ++k) points.row(k) = q_[static_cast<std::size_t>(i + k)].transpose();
    const Eigen::Matrix<double, 4, 3> in_u = m * points;  // ascending powers of u
    Piece piece;
    piece.duration = ts_;
    for (int k = 0; k < 4; ++k) piece.coeffs.row(k) = in_u.row(k) / std::pow(ts_, k);  // u = t/ts
    pieces.push_back(piece);
  }
  return Trajectory(std::move(pieces));
}

std::array<Eigen::Vector3d, 3> UniformBspline::boundaryPoints(const BoundaryState& state,
                                                              double ts) {
  const Eigen::Vector3d p = state.col(0), v = state.col(1), a = state.col(2);
  const Eigen::Vector3d q1 = p - a * ts * ts / 6.0;
  const Eigen::Vector3d half_sum = q1 + a * ts * ts / 2.0;  // (Q0 + Q2) / 2
  return {half_sum - v * ts, q1, half_sum + v * ts};
}

UniformBspline UniformBspline::fit(const std::vector<Eigen::Vector3d>& points, double ts,
                                   const BoundaryState& start, const BoundaryState& end) {
  if (points.size() < 2)
    throw std::invalid_argument("uniform B-spline fit: at least 2 points needed");
  if (!(std::isfinite(ts) && ts > 0.0))
    throw std::invalid_argument("uniform B-spline fit: the knot span must be positive");
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) throw std::invalid_argument("uniform B-spline fit: a point is not finite");
  }
  if (!start.allFinite() || !end.allFinite())
    throw std::invalid_argument("uniform B-spline fit: a boundary state is not finite");
  const int k = static_cast<int>(points.size()) - 1;  // segments
  const int n = k + 3;                                // control points
  const int rows = k + 5;
  std::vector<Eigen::Triplet<double>> a;
  Eigen::MatrixXd b(rows, 3);
  // Through every point: p_j = (Q_j + 4 Q_{j+1} + Q_{j+2}) / 6.
  for (int j = 0; j <= k; ++j) {
    a.emplace_back(j, j, 1.0 / 6.0);
    a.emplace_back(j, j + 1, 4.0 / 6.0);
    a.emplace_back(j, j + 2, 1.0 / 6.0);
    b.row(j) = points[static_cast<std::size_t>(j)].transpose();
  }
  // The end velocities (Q_{j+2} - Q_j) / (2 ts) and accelerations (Q_j - 2 Q_{j+1} + Q_{j+2}) /
  // ts^2.
  const int ends[2] = {0, k};
  for (int e = 0; e < 2; ++e) {
    const int j = ends[e];
    const BoundaryState& state = e == 0 ? start : end;
    const int rv = k + 1 + 2 * e, ra = rv + 1;
    a.emplace_back(rv, j, -1.0 / (2.0 * ts));
    a.emplace_back(rv, j + 2, 1.0 / (2.0 * ts));
    b.row(rv) = state.col(1).transpose();
    a.emplace_back(ra, j, 1.0 / (ts * ts));
    a.emplace_back(ra, j + 1, -2.0 / (ts * ts));
    a.emplace_back(ra, j + 2, 1.0 / (ts * ts));
    b.row(ra) = state.col(2).transpose();
  }
  Eigen::SparseMatrix<double> matrix(rows, n);
  matrix.setFromTriplets(a.begin(), a.end());
  matrix.makeCompressed();
  Eigen::SparseQR<Eigen::SparseMatrix<double>, Eigen::COLAMDOrdering<int>> qr(matrix);
  if (qr.info() != Eigen::Success)
    throw std::invalid_argument("uniform B-spline fit: the system could not be factored");
  const Eigen::MatrixXd q = qr.solve(b);
  std::vector<Eigen::Vector3d> control(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) control[static_cast<std::size_t>(i)] = q.row(i).transpose();
  return UniformBspline(std::move(control), ts);
}

}  // namespace gpa::traj
