// The penalties of the paper's objective (Eq. 7), each with its analytic gradient. The sampled
// ones read constraint points and accumulate weighted gradients into them (constraint_points.hpp
// then maps those onto c and T). Every function returns its weighted cost.
#pragma once

#include <Eigen/Core>

#include "planner/traj/constraint_points.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::traj {

struct DynamicLimits {
  double v = 2.0;   // m/s, max_v of Eq. 9 (set from the desired speed)
  double a = 6.0;   // m/s^2, max_a
  double j = 30.0;  // m/s^3, max_j
};

enum class VisibilityForm {
  kRatio,     // this paper: f = rho - Xi(v_k) / l_k (Eq. 16)
  kIros2021,  // the predecessor [wang2021visibility]: f = r_k^2 - Xi(v_k)^2 (Eq. 19)
};

struct VisibilityParams {
  int balls = 20;    // N of Eq. 3: balls v_k, k = 1..N-1 (k = N sits on the target: skipped)
  double rho = 0.8;  // rho of Eqs. 3-5: size of the confident field of view
  VisibilityForm form = VisibilityForm::kRatio;
  // J_vis is a time integral like the other sampled terms, but its integrand (19 distance queries
  // along a sightline of metres) varies slowly along the trajectory: its trapezoidal rule uses
  // every point_stride-th constraint point of each piece (and each piece's last), with the
  // weights of that coarser rule. 1 = every constraint point.
  int point_stride = 6;
};

// J_t = sum_i T_i (Eq. 8); adds weight to every dK/dT_i.
double executionTimePenalty(const Eigen::VectorXd& T, double weight, Eigen::VectorXd& gradT);

// J_d = sum over * in {v, a, j} of Eq. 10: trapezoidal sum of max(|p^(n)|^2 - max_*^2, 0)^3.
double feasibilityPenalty(ConstraintPoints& points, const DynamicLimits& limits, double weight);

// J_c: trapezoidal sum of max(clearance - d(p), 0)^3 with d the signed distance to the nearest
// obstacle surface (EGO-Planner's cubic hinge, here on a distance field).
double collisionPenalty(ConstraintPoints& points, const DistanceField& field, double clearance,
                        double weight);

// J_vis (Eqs. 15-16, or Eqs. 18-19 for kIros2021): trapezoidal sum over the constraint points
// j = 0, s, 2s, ..., kappa of each piece (s = point_stride) of
// F_vis(p) = sum_k max(f_vis(v_k), 0)^3, v_k = p + psi_k (target - p), psi_k = k / N.
// A piece's last point and the next piece's first are the same point: F_vis is evaluated once.
double visibilityPenalty(ConstraintPoints& points, const DistanceField& field,
                         const Eigen::Vector3d& target, const VisibilityParams& params,
                         double weight);

// F_vis of Eq. 14 (or 18) at one point, with dF/dp (and dF/dt for moving obstacles).
double visibilityCost(const DistanceField& field, const Eigen::Vector3d& p, double t,
                      const Eigen::Vector3d& target, const VisibilityParams& params,
                      Eigen::Vector3d& gradP, double& gradT);

// The visibility ratio min_k Xi(v_k) / l_k of a point (Eq. 5's left side): >= rho means the
// confident field of view is free. Used to measure what J_vis achieves.
double visibilityRatio(const DistanceField& field, const Eigen::Vector3d& p, double t,
                       const Eigen::Vector3d& target, int balls);

// J_u: uniform spacing of consecutive (distinct) constraint points, as the normalised variance
// of the squared spacings s_k = |p_{k+1} - p_k|^2: (1/n) sum (s_k / mean(s) - 1)^2. Zero for an
// evenly spaced trajectory at any speed. (EGO-Planner's mean fourth power also shortens the
// path, and so pulls against the desired speed; this form penalises only the unevenness.)
double uniformityPenalty(ConstraintPoints& points, double weight);

// J_s, the explicit speed-keeping term (planner/README.md, The optimiser): trapezoidal sum
// of the one-sided cubic hinge max(1 - |v|^2 / v_des^2, 0)^3 (normalised, so that its weight
// means the same at every desired speed: 1 at rest, about 1e-3 at 5 % below v_des). With J_d's
// max_v = v_des it holds the desired speed wherever the dynamics allow, which J_t alone does not
// in clutter.
double speedTrackingPenalty(ConstraintPoints& points, double desired_speed, double weight);

}  // namespace gpa::traj
