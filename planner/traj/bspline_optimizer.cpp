#include "planner/traj/bspline_optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace gpa::traj {
namespace {

// Points every `spacing` (at most) of arc along the polyline, both ends included, at least 5
// (a fit of 4 segments leaves one free control point).
std::vector<Eigen::Vector3d> resample(const std::vector<Eigen::Vector3d>& polyline,
                                      double spacing) {
  double length = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i)
    length += (polyline[i] - polyline[i - 1]).norm();
  const int segments = std::max(4, static_cast<int>(std::ceil(length / spacing)));
  std::vector<Eigen::Vector3d> out;
  std::size_t leg = 1;
  double leg_start = 0.0;
  for (int k = 0; k <= segments; ++k) {
    const double s = length * k / segments;
    while (leg + 1 < polyline.size() &&
           leg_start + (polyline[leg] - polyline[leg - 1]).norm() < s) {
      leg_start += (polyline[leg] - polyline[leg - 1]).norm();
      ++leg;
    }
    const double l = (polyline[leg] - polyline[leg - 1]).norm();
    const double f = l > 0.0 ? std::clamp((s - leg_start) / l, 0.0, 1.0) : 0.0;
    out.push_back(polyline[leg - 1] + f * (polyline[leg] - polyline[leg - 1]));
  }
  return out;
}

// max over the control points of |V| / v_max and sqrt(|A| / a_max), per axis.
double limitRatio(const UniformBspline& s, double v_max, double a_max) {
  double ratio = 0.0;
  for (const Eigen::Vector3d& v : s.velocityPoints())
    ratio = std::max(ratio, v.cwiseAbs().maxCoeff() / v_max);
  for (const Eigen::Vector3d& a : s.accelerationPoints())
    ratio = std::max(ratio, std::sqrt(a.cwiseAbs().maxCoeff() / a_max));
  return ratio;
}

// L-BFGS over the control points 3 .. N-4 of q, on cost(q, grad).
lbfgs::Result solve(std::vector<Eigen::Vector3d>& q, const lbfgs::Parameters& parameters,
                    const std::function<double(const std::vector<Eigen::Vector3d>&,
                                               std::vector<Eigen::Vector3d>&)>& cost) {
  const int free = static_cast<int>(q.size()) - 6;
  Eigen::VectorXd x(3 * free);
  for (int i = 0; i < free; ++i) x.segment<3>(3 * i) = q[static_cast<std::size_t>(i + 3)];
  std::vector<Eigen::Vector3d> work = q, grad;
  const lbfgs::Objective f = [&](const Eigen::VectorXd& y, Eigen::VectorXd& g) {
    for (int i = 0; i < free; ++i) work[static_cast<std::size_t>(i + 3)] = y.segment<3>(3 * i);
    const double value = cost(work, grad);
    for (int i = 0; i < free; ++i) g.segment<3>(3 * i) = grad[static_cast<std::size_t>(i + 3)];
    return value;
  };
  const lbfgs::Result r = lbfgs::minimize(x, f, parameters);
  for (int i = 0; i < free; ++i) q[static_cast<std::size_t>(i + 3)] = x.segment<3>(3 * i);
  return r;
}

}  // namespace

BsplineOptimizer::BsplineOptimizer(BsplineOptimizerConfig config, OptimizerConfig check)
    : config_(config), check_config_(check) {}

OptimizationResult BsplineOptimizer::optimize(const OptimizationProblem& problem) const {
  OptimizationResult out;
  if (!(problem.desired_speed > 0.0) || !std::isfinite(problem.desired_speed)) {
    out.message = "desired speed must be positive";
    return out;
  }
  if (!problem.start.allFinite() || !problem.target.allFinite()) {
    out.message = "start or target not finite";
    return out;
  }
  std::vector<Eigen::Vector3d> polyline = {problem.start.col(0)};
  for (const Eigen::Vector3d& p : problem.path) polyline.push_back(p);
  polyline.push_back(problem.target);
  const std::vector<Eigen::Vector3d> points = resample(polyline, config_.control_spacing);
  double arc = 0.0;
  for (std::size_t i = 1; i < points.size(); ++i) arc += (points[i] - points[i - 1]).norm();
  if (!(arc > 1e-6)) {
    out.message = "the target is where the drone is";
    return out;
  }
  const double spacing = arc / static_cast<double>(points.size() - 1);
  double ts = spacing / problem.desired_speed;
  BsplineCostConfig cost = config_.cost;
  cost.max_v = config_.speed_margin * problem.desired_speed;
  cost.inflation = check_config_.drone_radius + check_config_.safety_margin;
  BoundaryState end = BoundaryState::Zero();
  end.col(0) = problem.target;

  // 1-2. The fit and the rebound stage.
  // The fit is a least-squares one; the first and last three points are then set to give the
  // start and end states exactly (the runtime flies on from the start without a jump).
  auto pinned = [&](const UniformBspline& fitted) {
    std::vector<Eigen::Vector3d> q = fitted.controlPoints();
    const auto head = UniformBspline::boundaryPoints(problem.start, ts);
    const auto tail = UniformBspline::boundaryPoints(end, ts);
    for (std::size_t k = 0; k < 3; ++k) {
      q[k] = head[k];
      q[q.size() - 3 + k] = tail[k];
    }
    return q;
  };
  std::vector<Eigen::Vector3d> q = pinned(UniformBspline::fit(points, ts, problem.start, end));
  UniformBspline spline(q, ts);
  const TrajectoryOptimizer checker(check_config_);
  out.limits = check_config_.limits;
  for (int attempt = 0;; ++attempt) {
    const lbfgs::Result rebound =
        solve(q, config_.solver,
              [&](const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& g) {
                return bsplineCost(x, ts, problem.field, cost, &g).total();
              });
    out.iterations += rebound.iterations;
    out.evaluations += rebound.evaluations;
    spline = UniformBspline(q, ts);
    // 3. Lengthen the time when a limit is exceeded, then refine.
    const double ratio = limitRatio(spline, cost.max_v, cost.max_a);
    if (ratio > config_.feasibility_tolerance) {
      ++out.restarts;
      std::vector<Eigen::Vector3d> reference;  // the curve at its knots: the shape to keep
      for (int i = 0; i <= spline.segmentCount(); ++i) reference.push_back(spline.position(i * ts));
      ts *= ratio;
      q = pinned(UniformBspline::fit(reference, ts, problem.start, end));
      refine(q, reference, ts, cost, problem.field);
      spline = UniformBspline(q, ts);
    }
    // 4. The same post-check as our optimiser's, against the vehicle's limits; on a collision,
    // the rebound stage again with lambda_c doubled.
    out.trajectory = spline.toTrajectory();
    out.check = checker.check(out.trajectory, problem.field, out.limits);
    if (out.check.collision_free || attempt >= config_.collision_restarts) {
      out.status = rebound.status == lbfgs::Status::kMaxIterations ? OptimizerStatus::kMaxIterations
                                                                   : OptimizerStatus::kConverged;
      break;
    }
    cost.collision *= 2.0;
  }
  const BsplineCostTerms terms = bsplineCost(q, ts, problem.field, cost);
  out.cost.energy = terms.smoothness;
  out.cost.collision = terms.collision;
  out.cost.feasibility = terms.feasibility;
  if (!out.check.collision_free || !out.check.within_limits) {
    out.status = OptimizerStatus::kInfeasible;
    out.message = !out.check.collision_free
                      ? "clearance " + std::to_string(out.check.min_clearance) + " m"
                      : "over the vehicle's limits";
  }
  return out;
}

void BsplineOptimizer::refine(std::vector<Eigen::Vector3d>& q,
                              const std::vector<Eigen::Vector3d>& reference, double ts,
                              const BsplineCostConfig& cost, const DistanceField* field) const {
  const lbfgs::Result r =
      solve(q, config_.solver,
            [&](const std::vector<Eigen::Vector3d>& x, std::vector<Eigen::Vector3d>& g) {
              double f = bsplineCost(x, ts, field, cost, &g).total();
              // The fitness: each knot's point against the reference, anisotropic about its
              // tangent.
              for (std::size_t j = 0; j < reference.size(); ++j) {
                const Eigen::Vector3d p = (x[j] + 4.0 * x[j + 1] + x[j + 2]) / 6.0;
                const Eigen::Vector3d along =
                    reference[std::min(j + 1, reference.size() - 1)] - reference[j > 0 ? j - 1 : 0];
                const Eigen::Vector3d t = along.norm() > 1e-9 ? Eigen::Vector3d(along.normalized())
                                                              : Eigen::Vector3d::Zero();
                const Eigen::Vector3d d = p - reference[j];
                const double dt = d.dot(t);
                const Eigen::Vector3d across = d - dt * t;
                f += config_.fitness * (config_.fitness_tangent * dt * dt + across.squaredNorm());
                const Eigen::Vector3d gp =
                    config_.fitness * (2.0 * config_.fitness_tangent * dt * t + 2.0 * across);
                g[j] += gp / 6.0;
                g[j + 1] += 4.0 * gp / 6.0;
                g[j + 2] += gp / 6.0;
              }
              return f;
            });
  (void)r;  // its iterations are not reported: the rebound stage's are
}

}  // namespace gpa::traj
