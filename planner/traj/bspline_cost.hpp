// EGO-Planner's cost on a uniform cubic B-spline's control points (Zhou et al., RA-L 2021; the
// rebound stage of its v1 optimiser), for the baseline of the paper's speed-keeping comparison:
//   J = lambda_s J_s + lambda_c J_c + lambda_f J_f, all on control points, no sampling:
//   J_s = sum_i || Q_{i+3} - 3 Q_{i+2} + 3 Q_{i+1} - Q_i ||^2  (third differences, not scaled);
//   J_c = sum_i F(s_f - d(Q_i)), F(e) = e^3 for 0 < e <= s_f, 3 s_f e^2 - 3 s_f^2 e + s_f^3
//         beyond (a C^2 join to a quadratic), 0 for e <= 0, d the distance at the point to the
//         obstacles inflated by the drone's radius (EGO-Planner inflates its grid and finds d
//         from its {p, v} rebound pairs; the baseline here reads the same map's ESDF as our
//         optimiser does, less the radius);
//   J_f = sum over velocity points V_i and axes of (|V_i| - v_max)^2 / ts^2 where |V_i| exceeds
//         v_max, and over acceleration points A_i of (|A_i| - a_max)^2 where it exceeds a_max
//         (per axis: a box condition, so a diagonal may reach sqrt(3) v_max).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/traj/distance_field.hpp"

namespace gpa::traj {

struct BsplineCostConfig {
  double smoothness = 1.0;   // lambda_s
  double collision = 0.5;    // lambda_c
  double feasibility = 0.1;  // lambda_f
  double clearance = 0.5;    // s_f (EGO-Planner's dist0), m beyond the inflation
  double max_v = 2.0;        // m/s, per axis
  double max_a = 6.0;        // m/s^2, per axis
  double inflation = 0.0;    // m subtracted from the distance field (the drone's radius)
};

struct BsplineCostTerms {
  double smoothness = 0.0, collision = 0.0, feasibility = 0.0;  // weighted
  double total() const { return smoothness + collision + feasibility; }
};

// The cost of control points q (span ts) and, when `gradient` is given, dJ/dQ_i for every i
// (the caller keeps the fixed ones fixed). `field` none: no collision term.
BsplineCostTerms bsplineCost(const std::vector<Eigen::Vector3d>& q, double ts,
                             const DistanceField* field, const BsplineCostConfig& config,
                             std::vector<Eigen::Vector3d>* gradient = nullptr);

}  // namespace gpa::traj
