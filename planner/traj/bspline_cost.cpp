#include "planner/traj/bspline_cost.hpp"

#include <cmath>

namespace gpa::traj {

BsplineCostTerms bsplineCost(const std::vector<Eigen::Vector3d>& q, double ts,
                             const DistanceField* field, const BsplineCostConfig& c,
                             std::vector<Eigen::Vector3d>* gradient) {
  BsplineCostTerms terms;
  const std::size_t n = q.size();
  if (gradient) gradient->assign(n, Eigen::Vector3d::Zero());
  auto add = [&](std::size_t i, const Eigen::Vector3d& g) {
    if (gradient) (*gradient)[i] += g;
  };
  // J_s: third differences.
  for (std::size_t i = 0; i + 3 < n; ++i) {
    const Eigen::Vector3d jerk = q[i + 3] - 3.0 * q[i + 2] + 3.0 * q[i + 1] - q[i];
    terms.smoothness += c.smoothness * jerk.squaredNorm();
    const Eigen::Vector3d g = 2.0 * c.smoothness * jerk;
    add(i + 3, g);
    add(i + 2, -3.0 * g);
    add(i + 1, 3.0 * g);
    add(i, -g);
  }
  // J_c: the clearance at each control point.
  if (field) {
    const double sf = c.clearance;
    for (std::size_t i = 0; i < n; ++i) {
      const DistanceSample d = field->evaluate(q[i], 0.0);
      const double e = sf - (d.distance - c.inflation);
      if (e <= 0.0) continue;
      double f, df;
      if (e <= sf) {
        f = e * e * e;
        df = 3.0 * e * e;
      } else {
        f = 3.0 * sf * e * e - 3.0 * sf * sf * e + sf * sf * sf;
        df = 6.0 * sf * e - 3.0 * sf * sf;
      }
      terms.collision += c.collision * f;
      add(i, -c.collision * df * d.gradient);  // de/dQ = -grad d
    }
  }
  // J_f: per axis, velocity and acceleration points beyond the limits.
  const double inv_ts = 1.0 / ts, inv_ts2 = inv_ts * inv_ts;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const Eigen::Vector3d v = (q[i + 1] - q[i]) * inv_ts;
    for (int k = 0; k < 3; ++k) {
      const double excess = std::abs(v[k]) - c.max_v;
      if (excess <= 0.0) continue;
      terms.feasibility += c.feasibility * excess * excess * inv_ts2;
      // d/dv_k = 2 excess sign(v_k) / ts^2; dv_k/dQ_{i+1} = 1/ts, dv_k/dQ_i = -1/ts.
      const double g = c.feasibility * 2.0 * excess * std::copysign(1.0, v[k]) * inv_ts2 * inv_ts;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[k] = g;
      add(i + 1, e);
      add(i, -e);
    }
  }
  for (std::size_t i = 0; i + 2 < n; ++i) {
    const Eigen::Vector3d a = (q[i + 2] - 2.0 * q[i + 1] + q[i]) * inv_ts2;
    for (int k = 0; k < 3; ++k) {
      const double excess = std::abs(a[k]) - c.max_a;
      if (excess <= 0.0) continue;
      terms.feasibility += c.feasibility * excess * excess;
      const double g = c.feasibility * 2.0 * excess * std::copysign(1.0, a[k]) * inv_ts2;
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[k] = g;
      add(i + 2, e);
      add(i + 1, -2.0 * e);
      add(i, e);
    }
  }
  return terms;
}

}  // namespace gpa::traj
