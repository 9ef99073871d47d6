// The uniform cubic B-spline of EGO-Planner (Zhou et al., RA-L 2021), the baseline of the paper's
// speed-keeping comparison (Sec. VI-B): control points Q_0..Q_{N-1} (N >= 4) with a fixed knot
// span ts; segment i (i = 0..N-4) runs over t in [i ts, (i+1) ts] and is, with u = t / ts - i,
//   p(u) = [1 u u^2 u^3] M [Q_i Q_{i+1} Q_{i+2} Q_{i+3}]^T,
//   M = 1/6 [[1 4 1 0], [-3 0 3 0], [3 -6 3 0], [-1 3 -3 1]].
// Its velocity and acceleration are B-splines of degree 2 and 1 on the control points
// V_i = (Q_{i+1} - Q_i) / ts and A_i = (V_{i+1} - V_i) / ts; by the convex hull property each
// axis of the velocity (acceleration) stays within the range of the V (A) points, the per-axis
// feasibility condition EGO-Planner checks. Written by hand: no packaged library has this
// uniform form with its fit and its conversion to polynomial pieces.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "planner/traj/minco.hpp"
#include "planner/traj/polynomial_trajectory.hpp"

namespace gpa::traj {

class UniformBspline {
 public:
  // Throws std::invalid_argument for fewer than 4 points, a span not positive or a point not
  // finite.
  UniformBspline(std::vector<Eigen::Vector3d> control_points, double knot_span);

  const std::vector<Eigen::Vector3d>& controlPoints() const { return q_; }
  double knotSpan() const { return ts_; }
  int segmentCount() const { return static_cast<int>(q_.size()) - 3; }
  double duration() const { return ts_ * segmentCount(); }

  // The n-th time derivative (n = 0..3) at t, clamped to [0, duration()].
  Eigen::Vector3d derivative(double t, int n) const;
  Eigen::Vector3d position(double t) const { return derivative(t, 0); }

  // The control points of the velocity (N - 1) and acceleration (N - 2) splines.
  std::vector<Eigen::Vector3d> velocityPoints() const;
  std::vector<Eigen::Vector3d> accelerationPoints() const;

  // The same curve as quintic pieces of duration ts (the two top coefficients zero): what the
  // runtime flies.
  Trajectory toTrajectory() const;

  // The B-spline of span ts through `points` (sampled every ts; at least 2) with the given
  // velocity and acceleration at both ends: the (K + 4) x (K + 2) least-squares system of
  // EGO-Planner's parameterizeToBspline (its 1-4-1 rows, the end derivatives' rows), solved
  // once for the three axes by a sparse QR. Throws std::invalid_argument on bad input.
  // The three control points that give a segment's end exactly the state (p, v, a): with
  // Q1 = p - a ts^2 / 6, Q0 = Q1 + a ts^2 / 2 - v ts, Q2 = Q1 + a ts^2 / 2 + v ts (from
  // p = (Q0 + 4 Q1 + Q2) / 6, v = (Q2 - Q0) / (2 ts), a = (Q0 - 2 Q1 + Q2) / ts^2).
  static std::array<Eigen::Vector3d, 3> boundaryPoints(const BoundaryState& state, double ts);

  static UniformBspline fit(const std::vector<Eigen::Vector3d>& points, double knot_span,
                            const BoundaryState& start, const BoundaryState& end);

 private:
  std::vector<Eigen::Vector3d> q_;
  double ts_;
};

}  // namespace gpa::traj
