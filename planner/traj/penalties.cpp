#include "planner/traj/penalties.hpp"

#include <algorithm>
#include <cmath>

namespace gpa::traj {
namespace {

// max(x, 0)^3 and its derivative 3 max(x, 0)^2.
inline double cubicHinge(double x, double& slope) {
  if (x <= 0.0) {
    slope = 0.0;
    return 0.0;
  }
  slope = 3.0 * x * x;
  return x * x * x;
}

// Adds w * P at a constraint point with the quadrature weight: the cost, dK/dweight and the
// scaling of the point-wise gradient all follow from K = w * weight_ij * P.
inline double quadrature(const ConstraintPoint& p, ConstraintPointGradient& g, double w, double P) {
  g.weight += w * P;
  return w * p.weight * P;
}

}  // namespace

double executionTimePenalty(const Eigen::VectorXd& T, double weight, Eigen::VectorXd& gradT) {
  gradT.array() += weight;  // Eq. 8: dJ_t/dT = 1
  return weight * T.sum();
}

double feasibilityPenalty(ConstraintPoints& points, const DynamicLimits& limits, double weight) {
  const double v2 = limits.v * limits.v, a2 = limits.a * limits.a, j2 = limits.j * limits.j;
  double cost = 0.0;
  auto& grads = points.gradients();
  const auto& pts = points.points();
  for (size_t k = 0; k < pts.size(); ++k) {
    const ConstraintPoint& p = pts[k];
    ConstraintPointGradient& g = grads[k];
    double sv, sa, sj;
    // Eq. 9: G_* = |p^(n)|^2 - max_*^2; Eq. 13: dG/dp^(n) = 2 p^(n).
    const double P = cubicHinge(p.vel.squaredNorm() - v2, sv) +
                     cubicHinge(p.acc.squaredNorm() - a2, sa) +
                     cubicHinge(p.jerk.squaredNorm() - j2, sj);
    if (P == 0.0) continue;
    const double s = weight * p.weight * 2.0;
    g.vel += s * sv * p.vel;
    g.acc += s * sa * p.acc;
    g.jerk += s * sj * p.jerk;
    cost += quadrature(p, g, weight, P);
  }
  return cost;
}

double collisionPenalty(ConstraintPoints& points, const DistanceField& field, double clearance,
                        double weight) {
  double cost = 0.0;
  auto& grads = points.gradients();
  const auto& pts = points.points();
  for (size_t k = 0; k < pts.size(); ++k) {
    const ConstraintPoint& p = pts[k];
    const DistanceSample d = field.evaluate(p.pos, p.t_abs);
    double slope;
    const double P = cubicHinge(clearance - d.distance, slope);
    if (P == 0.0) continue;
    ConstraintPointGradient& g = grads[k];
    const double s = weight * p.weight * slope;
    g.pos -= s * d.gradient;
    g.t_abs -= s * d.rate;
    cost += quadrature(p, g, weight, P);
  }
  return cost;
}

double visibilityCost(const DistanceField& field, const Eigen::Vector3d& p, double t,
                      const Eigen::Vector3d& target, const VisibilityParams& params,
                      Eigen::Vector3d& gradP, double& gradT) {
  gradP.setZero();
  gradT = 0.0;
  const Eigen::Vector3d to_target = target - p;
  const double D = to_target.norm();
  if (D < 1e-6) return 0.0;
  const Eigen::Vector3d dD_dp = -to_target / D;  // d|v - p| / dp
  const int N = params.balls;
  double F = 0.0;
  for (int k = 1; k < N; ++k) {  // k = N is the target itself: skipped
    const double psi = static_cast<double>(k) / N;
    const Eigen::Vector3d vk = p + psi * to_target;  // Eq. 3
    const DistanceSample xi = field.evaluate(vk, t);
    double f, slope;
    Eigen::Vector3d df_dp;
    double df_dt;
    if (params.form == VisibilityForm::kRatio) {
      const double l = psi * D;          // Eq. 5
      f = params.rho - xi.distance / l;  // Eq. 16
      // Eq. 17: dXi(v_k)/dp = (1 - psi) grad Xi; dl/dp = psi dD/dp.
      df_dp = (xi.distance / (l * l)) * psi * dD_dp - ((1.0 - psi) / l) * xi.gradient;
      df_dt = -xi.rate / l;
    } else {
      const double r = params.rho * psi * D;  // Eq. 3
      f = r * r - xi.distance * xi.distance;  // Eq. 19
      df_dp = 2.0 * r * params.rho * psi * dD_dp - 2.0 * xi.distance * (1.0 - psi) * xi.gradient;
      df_dt = -2.0 * xi.distance * xi.rate;
    }
    const double c = cubicHinge(f, slope);  // Eq. 14 / 18
    if (c == 0.0) continue;
    F += c;
    gradP += slope * df_dp;
    gradT += slope * df_dt;
  }
  return F;
}

double visibilityRatio(const DistanceField& field, const Eigen::Vector3d& p, double t,
                       const Eigen::Vector3d& target, int balls) {
  const double D = (target - p).norm();
  if (D < 1e-6) return std::numeric_limits<double>::infinity();
  double ratio = std::numeric_limits<double>::infinity();
  for (int k = 1; k < balls; ++k) {
    const double psi = static_cast<double>(k) / balls;
    const double xi = field.evaluate(p + psi * (target - p), t).distance;
    ratio = std::min(ratio, xi / (psi * D));
  }
  return ratio;
}

double visibilityPenalty(ConstraintPoints& points, const DistanceField& field,
                         const Eigen::Vector3d& target, const VisibilityParams& params,
                         double weight) {
  const int kappa = points.kappa();
  const int M = points.pieceCount();
  if (kappa < 1 || M < 1) return 0.0;
  const int stride = std::clamp(params.point_stride, 1, kappa);
  auto& grads = points.gradients();
  const auto& pts = points.points();
  // The coarse rule's weight of node j (nodes 0, s, 2s, ..., kappa) over the fine rule's
  // omega_j (1/2 at the ends, 1 inside): (h_left + h_right) / 2 / omega_j, h in fine steps.
  auto scale = [&](int j) {
    const int left = j == 0 ? 0 : (j == kappa ? kappa - ((kappa - 1) / stride) * stride : stride);
    const int right = j == kappa ? 0 : std::min(stride, kappa - j);
    const double omega = (j == 0 || j == kappa) ? 0.5 : 1.0;
    return 0.5 * (left + right) / omega;
  };
  auto apply = [&](int k, double c, double F, const Eigen::Vector3d& gp, double gt) {
    const ConstraintPoint& p = pts[static_cast<size_t>(k)];
    ConstraintPointGradient& g = grads[static_cast<size_t>(k)];
    const double s = weight * c * p.weight;
    g.pos += s * gp;
    g.t_abs += s * gt;
    return quadrature(p, g, weight * c, F);  // Eq. 15
  };
  double cost = 0.0;
  Eigen::Vector3d gp;
  double gt;
  bool first_done = false;  // j = 0 of this piece was done with j = kappa of the previous one
  for (int i = 0; i < M; ++i) {
    for (int j = first_done ? stride : 0; j <= kappa;
         j = j == kappa ? kappa + 1 : std::min(j + stride, kappa)) {
      const int k = points.index(i, j);
      const ConstraintPoint& p = pts[static_cast<size_t>(k)];
      // A continuous trajectory's last point of a piece is the next piece's first (to rounding):
      // one evaluation serves both.
      const int next = j == kappa && i + 1 < M ? points.index(i + 1, 0) : -1;
      const bool twin = next >= 0 &&
                        (pts[static_cast<size_t>(next)].pos - p.pos).squaredNorm() < 1e-18 &&
                        std::abs(pts[static_cast<size_t>(next)].t_abs - p.t_abs) < 1e-9;
      if (j == kappa) first_done = twin;
      const double F = visibilityCost(field, p.pos, p.t_abs, target, params, gp, gt);
      if (F == 0.0) continue;
      cost += apply(k, scale(j), F, gp, gt);
      if (twin) cost += apply(next, scale(0), F, gp, gt);
    }
  }
  return cost;
}

double uniformityPenalty(ConstraintPoints& points, double weight) {
  // Distinct points in order: j = 0..kappa-1 of every piece, then the very last point (the point
  // j = kappa of piece i coincides with j = 0 of piece i + 1).
  const int kappa = points.kappa();
  const int M = points.pieceCount();
  const int n_points = M * kappa + 1;
  const int n = n_points - 1;  // spacings
  if (n < 2) return 0.0;
  auto point_index = [&](int m) {
    return m == M * kappa ? points.index(M - 1, kappa) : points.index(m / kappa, m % kappa);
  };
  const auto& pts = points.points();
  auto& grads = points.gradients();
  double mean = 0.0;
  for (int m = 0; m < n; ++m) {
    mean += (pts[static_cast<size_t>(point_index(m + 1))].pos -
             pts[static_cast<size_t>(point_index(m))].pos)
                .squaredNorm();
  }
  mean /= n;
  if (mean < 1e-12) return 0.0;
  // J = (1/n) sum u_k^2, u_k = s_k / m - 1, m = mean(s).
  double J = 0.0, sum_us = 0.0;
  for (int m = 0; m < n; ++m) {
    const double s = (pts[static_cast<size_t>(point_index(m + 1))].pos -
                      pts[static_cast<size_t>(point_index(m))].pos)
                         .squaredNorm();
    const double u = s / mean - 1.0;
    J += u * u;
    sum_us += u * s;
  }
  J /= n;
  // dJ/ds_k = 2 u_k / (n m) - 2 sum_l(u_l s_l) / (n^2 m^2).
  const double common = 2.0 * sum_us / (static_cast<double>(n) * n * mean * mean);
  for (int m = 0; m < n; ++m) {
    const size_t a = static_cast<size_t>(point_index(m)),
                 b = static_cast<size_t>(point_index(m + 1));
    const Eigen::Vector3d delta = pts[b].pos - pts[a].pos;
    const double u = delta.squaredNorm() / mean - 1.0;
    const double dJ_ds = 2.0 * u / (n * mean) - common;
    const Eigen::Vector3d g = weight * dJ_ds * 2.0 * delta;
    grads[b].pos += g;
    grads[a].pos -= g;
  }
  return weight * J;
}

double speedTrackingPenalty(ConstraintPoints& points, double desired_speed, double weight) {
  const double inv_v2 = 1.0 / (desired_speed * desired_speed);
  double cost = 0.0;
  auto& grads = points.gradients();
  const auto& pts = points.points();
  for (size_t k = 0; k < pts.size(); ++k) {
    const ConstraintPoint& p = pts[k];
    double slope;
    const double P = cubicHinge(1.0 - p.vel.squaredNorm() * inv_v2, slope);
    if (P == 0.0) continue;
    ConstraintPointGradient& g = grads[k];
    g.vel -= weight * p.weight * slope * 2.0 * inv_v2 * p.vel;
    cost += quadrature(p, g, weight, P);
  }
  return cost;
}

}  // namespace gpa::traj
