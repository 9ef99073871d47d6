#include "planner/traj/trajectory_optimizer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "planner/traj/time_map.hpp"

namespace gpa::traj {
namespace {

// Which limits the post-check found exceeded, by how much: "post-check: dynamic limits exceeded:
// jerk 33.1 m/s^3 over the limit 30 (+5%)".
std::string limitsMessage(const TrajectoryCheck& c, const DynamicLimits& limits, double tolerance) {
  struct Entry {
    const char* name;
    double value, limit;
    const char* unit;
  };
  const Entry entries[] = {{"speed", c.max_v, limits.v, "m/s"},
                           {"acceleration", c.max_a, limits.a, "m/s^2"},
                           {"jerk", c.max_j, limits.j, "m/s^3"}};
  std::string out = "post-check: dynamic limits exceeded";
  const char* separator = ":";
  for (const Entry& e : entries) {
    if (e.value <= (1.0 + tolerance) * e.limit) continue;
    char text[160];
    std::snprintf(text, sizeof text, "%s %s %.3g %s over the limit %.3g (+%.0f%%)", separator,
                  e.name, e.value, e.unit, e.limit, 100.0 * tolerance);
    out += text;
    separator = ",";
  }
  return out;
}

// Where the post-check found the trajectory too near an obstacle: "post-check: clearance 0.165 m
// is below the drone radius 0.250 m at 1.37 s of 3.51 s, (5.28, -2.13, 1.55)".
std::string clearanceMessage(const TrajectoryCheck& c, double duration, double drone_radius) {
  const bool head = c.required_clearance < drone_radius;
  char text[200];
  std::snprintf(text, sizeof text,
                "post-check: clearance %.3f m is below %s %.3f m at %.2f s of %.2f s, "
                "(%.2f, %.2f, %.2f)",
                c.min_clearance, head ? "the clearance at the start" : "the drone radius",
                c.required_clearance, c.min_clearance_t, duration, c.min_clearance_at.x(),
                c.min_clearance_at.y(), c.min_clearance_at.z());
  return text;
}

bool finite(const Eigen::Ref<const Eigen::MatrixXd>& m) { return m.allFinite(); }

// The weighted J_d above which the warm start is stretched in time before the solve (limits
// exceeded several times over; a feasible warm start is below 1).
constexpr double kWarmStartFeasibilityCeiling = 1e6;

// The warm start: inner waypoints and durations along the polyline start -> path -> target. Every
// polyline vertex is kept as a waypoint (so the topology the path encodes survives), except one
// closer than a quarter piece to the vertex before it or to the target: such a piece would need
// accelerations far beyond the limits, which the cubic hinges of J_d turn into a cost no line
// search recovers from. Each segment is split into pieces of about piece_length.
struct WarmStart {
  Eigen::Matrix3Xd q;
  Eigen::VectorXd T;
  std::vector<double> lengths;
};

WarmStart warmStart(const std::vector<Eigen::Vector3d>& polyline_in, double piece_length,
                    double speed) {
  const double min_spacing = 0.25 * piece_length;
  std::vector<Eigen::Vector3d> polyline{polyline_in.front()};
  for (size_t s = 1; s + 1 < polyline_in.size(); ++s) {
    if ((polyline_in[s] - polyline.back()).norm() >= min_spacing &&
        (polyline_in[s] - polyline_in.back()).norm() >= min_spacing) {
      polyline.push_back(polyline_in[s]);
    }
  }
  polyline.push_back(polyline_in.back());
  std::vector<Eigen::Vector3d> waypoints{polyline.front()};
  for (size_t s = 1; s < polyline.size(); ++s) {
    const Eigen::Vector3d a = polyline[s - 1], b = polyline[s];
    const int n = std::max(1, static_cast<int>(std::lround((b - a).norm() / piece_length)));
    for (int k = 1; k <= n; ++k) waypoints.push_back(a + (b - a) * (static_cast<double>(k) / n));
  }
  const int M = static_cast<int>(waypoints.size()) - 1;
  WarmStart w;
  w.q.resize(3, M - 1);
  w.T.resize(M);
  for (int i = 0; i < M; ++i) {
    const double len =
        (waypoints[static_cast<size_t>(i + 1)] - waypoints[static_cast<size_t>(i)]).norm();
    w.lengths.push_back(len);
    // Accelerating from and braking to rest take longer than cruising.
    const double slow = (i == 0 || i == M - 1) ? 1.5 : 1.0;
    w.T(i) = std::max(0.05, slow * len / speed);
    if (i + 1 < M) w.q.col(i) = waypoints[static_cast<size_t>(i + 1)];
  }
  return w;
}

}  // namespace

const char* toString(OptimizerStatus s) {
  switch (s) {
    case OptimizerStatus::kConverged:
      return "converged";
    case OptimizerStatus::kMaxIterations:
      return "max_iterations";
    case OptimizerStatus::kLineSearchFailed:
      return "line_search_failed";
    case OptimizerStatus::kInfeasible:
      return "infeasible";
    case OptimizerStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

double TrajectoryOptimizer::evaluate(const Eigen::VectorXd& x, Eigen::VectorXd& grad,
                                     CostBreakdown* breakdown) {
  const int M = pieces_;
  const int nq = 3 * (M - 1);
  q_ = Eigen::Map<const Eigen::Matrix3Xd>(x.data(), 3, M - 1);
  for (int i = 0; i < M; ++i) T_(i) = durationFromTau(x(nq + i));
  minco_.setParameters(q_, T_);

  gradC_.setZero();
  gradT_.setZero();
  const PenaltyWeights& w = weights_;
  CostBreakdown c;
  c.energy = w.energy * minco_.energy();
  minco_.addEnergyGradient(gradC_, gradT_);
  if (w.energy != 1.0) {
    gradC_ *= w.energy;
    gradT_ *= w.energy;
  }

  points_.sample(minco_.coefficients(), T_, kappa_);
  c.feasibility = feasibilityPenalty(points_, limits_, w.feasibility);
  if (problem_->field) {
    const double clearance = config_.drone_radius + config_.safety_margin;
    c.collision = collisionPenalty(points_, *problem_->field, clearance, w.collision);
    if (problem_->visibility_target && w.visibility > 0.0) {
      c.visibility = visibilityPenalty(points_, *problem_->field, *problem_->visibility_target,
                                       config_.visibility, w.visibility);
    }
  }
  if (w.uniformity > 0.0) c.uniformity = uniformityPenalty(points_, w.uniformity);
  if (w.speed > 0.0) c.speed = speedTrackingPenalty(points_, limits_.v, w.speed);
  points_.propagate(gradC_, gradT_);
  c.time = executionTimePenalty(T_, w.time, gradT_);

  minco_.propagateGradient(gradC_, gradT_, gradQ_, gradTotalT_);
  grad.head(nq) = Eigen::Map<const Eigen::VectorXd>(gradQ_.data(), nq);
  for (int i = 0; i < M; ++i) grad(nq + i) = gradTotalT_(i) * durationDerivative(x(nq + i));
  if (breakdown) *breakdown = c;
  return c.total();
}

TrajectoryCheck TrajectoryOptimizer::check(const Trajectory& trajectory, const DistanceField* field,
                                           const DynamicLimits& limits) const {
  TrajectoryCheck out;
  out.min_clearance = std::numeric_limits<double>::infinity();
  double t0 = 0.0;
  for (int i = 0; i < trajectory.pieceCount(); ++i) {
    const Piece& piece = trajectory.piece(i);
    // Arc length of the piece from a coarse sampling, then about `spacing` between samples.
    double length = 0.0;
    Eigen::Vector3d prev = piece.position(0.0);
    for (int k = 1; k <= 32; ++k) {
      const Eigen::Vector3d p = piece.position(piece.duration * k / 32.0);
      length += (p - prev).norm();
      prev = p;
    }
    const int n = std::max(16, static_cast<int>(std::ceil(length / config_.check.spacing)));
    for (int k = 0; k <= n; ++k) {
      const double t = piece.duration * k / n;
      const Eigen::Matrix<double, kCoeffsPerPiece, 5> B = basisDerivatives(t);
      const Eigen::Matrix<double, 3, 5> D = piece.coeffs.transpose() * B;
      out.max_v = std::max(out.max_v, D.col(1).norm());
      out.max_a = std::max(out.max_a, D.col(2).norm());
      out.max_j = std::max(out.max_j, D.col(3).norm());
      if (field) {
        if (const double d = field->evaluate(D.col(0), t0 + t).distance; d < out.min_clearance) {
          out.min_clearance = d;
          out.min_clearance_t = t0 + t;
          out.min_clearance_at = D.col(0);
        }
      }
    }
    t0 += piece.duration;
  }
  if (!field) out.min_clearance = kFreeSpaceDistance;
  // A head already nearer than the radius (the map grew a voxel towards a drone that was clear):
  // the trajectory must not come nearer than it starts (less 1 cm for the interpolation's
  // ripple), so that the way out is a valid plan and the drone is never trapped in a hover.
  out.head_clearance = field && !trajectory.empty()
                           ? field->evaluate(trajectory.position(0.0), 0.0).distance
                           : kFreeSpaceDistance;
  out.required_clearance = std::min(config_.drone_radius, out.head_clearance - 0.01);
  out.collision_free = out.min_clearance >= out.required_clearance;
  const double tol = 1.0 + config_.check.limit_tolerance;
  // The head state may itself exceed the limits (a throttle cut at speed); what the trajectory
  // must not do is go beyond max(limit, head value).
  const Eigen::Vector3d v0 =
      trajectory.empty() ? Eigen::Vector3d::Zero() : trajectory.velocity(0.0);
  const Eigen::Vector3d a0 =
      trajectory.empty() ? Eigen::Vector3d::Zero() : trajectory.acceleration(0.0);
  out.within_limits = out.max_v <= tol * std::max(limits.v, v0.norm()) &&
                      out.max_a <= tol * std::max(limits.a, a0.norm()) &&
                      out.max_j <= tol * limits.j;
  return out;
}

std::string TrajectoryOptimizer::setup(const OptimizationProblem& problem, Eigen::VectorXd& x) {
  if (!finite(problem.start)) return "start state is not finite";
  if (!finite(problem.target)) return "target is not finite";
  if (!std::isfinite(problem.desired_speed) || problem.desired_speed <= 0.0) {
    return "desired_speed must be a positive number";
  }
  if (problem.visibility_target && !finite(*problem.visibility_target)) {
    return "visibility_target is not finite";
  }
  for (size_t i = 0; i < problem.path.size(); ++i) {
    if (!finite(problem.path[i])) return "path[" + std::to_string(i) + "] is not finite";
  }
  if (!(config_.limits.v > 0 && config_.limits.a > 0 && config_.limits.j > 0)) {
    return "limits must be positive";
  }

  // The polyline without repeated points.
  std::vector<Eigen::Vector3d> polyline{problem.start.col(0)};
  for (const Eigen::Vector3d& p : problem.path) {
    if ((p - polyline.back()).norm() > 1e-6) polyline.push_back(p);
  }
  if ((problem.target - polyline.back()).norm() > 1e-6) {
    polyline.push_back(problem.target);
  } else {
    polyline.back() = problem.target;
  }
  if (polyline.size() < 2) return "target coincides with the start position";

  // Desired speed from the throttle sets max_v (paper Sec. V-C-2), capped by the vehicle.
  limits_ = config_.limits;
  limits_.v = std::min(problem.desired_speed, config_.limits.v);
  weights_ = config_.weights;
  problem_ = &problem;

  const WarmStart warm = warmStart(polyline, config_.piece_length, limits_.v);
  pieces_ = static_cast<int>(warm.T.size());
  // Sample spacing v T / kappa at most half the clearance, so that no obstacle slips between two
  // constraint points (the fine post-check catches the rest), with room for pieces that stretch
  // by half during the solve.
  const double clearance = config_.drone_radius + config_.safety_margin;
  const double longest = *std::max_element(warm.lengths.begin(), warm.lengths.end());
  kappa_ = std::clamp(static_cast<int>(std::ceil(1.5 * longest / (0.5 * clearance))), config_.kappa,
                      std::max(config_.kappa, config_.max_kappa));

  BoundaryState tail = BoundaryState::Zero();
  tail.col(0) = problem.target;
  minco_.reset(problem.start, tail, pieces_);
  const int nq = 3 * (pieces_ - 1);
  q_.resize(3, pieces_ - 1);
  gradQ_.resize(3, pieces_ - 1);
  T_.resize(pieces_);
  gradT_.resize(pieces_);
  gradTotalT_.resize(pieces_);
  gradC_.resize(6 * pieces_, 3);

  x.resize(nq + pieces_);
  x.head(nq) = Eigen::Map<const Eigen::VectorXd>(warm.q.data(), nq);
  for (int i = 0; i < pieces_; ++i) x(nq + i) = tauFromDuration(warm.T(i));
  return {};
}

double TrajectoryOptimizer::objective(const OptimizationProblem& problem, Eigen::VectorXd& x,
                                      Eigen::VectorXd& grad, std::string* message) {
  Eigen::VectorXd warm;
  const std::string error = setup(problem, warm);
  if (!error.empty()) {
    if (message) *message = error;
    return std::numeric_limits<double>::quiet_NaN();
  }
  if (x.size() == 0) x = warm;
  if (x.size() != warm.size()) {
    if (message)
      *message =
          "x has " + std::to_string(x.size()) + " entries, expected " + std::to_string(warm.size());
    return std::numeric_limits<double>::quiet_NaN();
  }
  grad.resize(x.size());
  const double f = evaluate(x, grad, nullptr);
  problem_ = nullptr;
  return f;
}

OptimizationResult TrajectoryOptimizer::optimize(const OptimizationProblem& problem) {
  OptimizationResult result;
  auto invalid = [&result](std::string why) {
    result.status = OptimizerStatus::kInvalidInput;
    result.message = std::move(why);
    return result;
  };
  Eigen::VectorXd x;
  if (std::string error = setup(problem, x); !error.empty()) return invalid(error);
  result.limits = limits_;

  const lbfgs::Objective objective = [this](const Eigen::VectorXd& v, Eigen::VectorXd& g) {
    return evaluate(v, g, nullptr);
  };
  // A warm start far beyond the limits (a short piece into a sharp corner) costs 1e20 and more:
  // its gradient is so steep that no line search finds a step. Stretch its durations first.
  {
    const int nq = 3 * (pieces_ - 1);
    Eigen::VectorXd g(x.size());
    for (int stretch = 0; stretch < 8; ++stretch) {
      CostBreakdown c;
      evaluate(x, g, &c);
      if (std::isfinite(c.feasibility) && c.feasibility <= kWarmStartFeasibilityCeiling) break;
      for (int i = 0; i < pieces_; ++i)
        x(nq + i) = tauFromDuration(1.5 * durationFromTau(x(nq + i)));
    }
  }
  lbfgs::Result solve{};
  lbfgs::Parameters solver = config_.solver;
  for (int attempt = 0;; ++attempt) {
    solve = lbfgs::minimize(x, objective, solver);
    result.iterations += solve.iterations;
    result.evaluations += solve.evaluations;
    if (solve.status == lbfgs::Status::kInvalidParameters ||
        solve.status == lbfgs::Status::kNonFiniteStart) {
      return invalid(std::string("solver refused the problem: ") + lbfgs::toString(solve.status));
    }
    Eigen::VectorXd g(x.size());
    evaluate(x, g, &result.cost);
    result.trajectory = minco_.trajectory();
    result.check = check(result.trajectory, problem.field, limits_);
    if ((result.check.collision_free && result.check.within_limits) ||
        attempt >= config_.max_restarts) {
      break;
    }
    // Warm restart with the violated terms weighted up (EGO-Planner's restart, here with an
    // honest outcome below).
    ++result.restarts;
    if (!result.check.collision_free) weights_.collision *= config_.restart_collision_gain;
    if (!result.check.within_limits) weights_.feasibility *= config_.restart_collision_gain;
    // A restart runs a fixed number of iterations: the violated term is a small part of the whole
    // cost, and the relative-decrease test would stop it within `past` iterations, before it has
    // moved (three restarts of 3 iterations each leave the speed 5 % over its limit).
    solver.past = 0;
    solver.max_iterations = config_.restart_iterations;
  }

  if (!result.check.collision_free || !result.check.within_limits) {
    result.status = OptimizerStatus::kInfeasible;
    result.message =
        !result.check.collision_free
            ? clearanceMessage(result.check, result.trajectory.duration(), config_.drone_radius)
            : limitsMessage(result.check, limits_, config_.check.limit_tolerance);
  } else if (lbfgs::isConverged(solve.status)) {
    result.status = OptimizerStatus::kConverged;
  } else if (solve.status == lbfgs::Status::kMaxIterations) {
    result.status = OptimizerStatus::kMaxIterations;
  } else {
    result.status = OptimizerStatus::kLineSearchFailed;
    result.message = lbfgs::toString(solve.status);
  }
  problem_ = nullptr;
  return result;
}

}  // namespace gpa::traj
