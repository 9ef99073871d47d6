// The perception-aware spatial-temporal trajectory optimiser (paper Sec. V-C, Eq. 7): MINCO
// (s = 3) over inner waypoints q and virtual times tau, the penalties J_e, J_t, J_d, J_vis, J_c,
// J_u (and J_s), L-BFGS with the Lewis-Overton line search, a warm start through a polyline
// (the topological path) and a fine post-check of clearance and limits with an honest status.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "planner/traj/distance_field.hpp"
#include "planner/traj/minco.hpp"
#include "planner/traj/optimizer_config.hpp"
#include "planner/traj/polynomial_trajectory.hpp"

namespace gpa::traj {

struct OptimizationProblem {
  BoundaryState start = BoundaryState::Zero();       // columns p, v, a
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // reached at rest
  std::vector<Eigen::Vector3d> path;  // warm-start polyline between start and target (may be empty)
  double desired_speed = 1.0;         // m/s, from the throttle
  std::optional<Eigen::Vector3d> visibility_target;  // v of Eq. 3; none: J_vis off
  const DistanceField* field = nullptr;              // none: free space
};

enum class OptimizerStatus {
  kConverged,         // the solver met its tolerance and the post-check passed
  kMaxIterations,     // the iteration cap stopped it; the post-check passed
  kLineSearchFailed,  // the line search found no acceptable step; the post-check passed
  kInfeasible,        // the post-check failed (collision or limits), after the restarts
  kInvalidInput,      // the problem itself is malformed (see message)
};
const char* toString(OptimizerStatus s);

struct CostBreakdown {
  double energy = 0, time = 0, feasibility = 0, collision = 0, visibility = 0, uniformity = 0,
         speed = 0;
  double total() const {
    return energy + time + feasibility + collision + visibility + uniformity + speed;
  }
};

// The fine post-check on the finished trajectory.
struct TrajectoryCheck {
  double min_clearance = 0.0;    // m, distance of the path to the nearest obstacle surface
  double min_clearance_t = 0.0;  // s from the trajectory's start: where that minimum lies ...
  Eigen::Vector3d min_clearance_at = Eigen::Vector3d::Zero();  // ... and its position
  double max_v = 0.0, max_a = 0.0, max_j = 0.0;
  double head_clearance = 0.0;      // m, at the trajectory's start
  double required_clearance = 0.0;  // drone radius, or less when the head is nearer (see below)
  // min_clearance >= required_clearance = min(drone radius, head_clearance - 0.01): a trajectory
  // that starts within the radius (the map moved) may leave, never come nearer.
  bool collision_free = false;
  bool within_limits = false;  // max_* <= (1 + tolerance) limit_*
};

struct OptimizationResult {
  OptimizerStatus status = OptimizerStatus::kInvalidInput;
  std::string message;
  Trajectory trajectory;
  CostBreakdown cost;
  int iterations = 0;
  int evaluations = 0;
  int restarts = 0;
  DynamicLimits limits;  // the limits used (max_v from the desired speed)
  TrajectoryCheck check;
};

class TrajectoryOptimizer {
 public:
  explicit TrajectoryOptimizer(OptimizerConfig config = {}) : config_(config) {}
  const OptimizerConfig& config() const { return config_; }

  OptimizationResult optimize(const OptimizationProblem& problem);

  // The whole objective of Eq. 7 (plus J_s) and its gradient at x = [q, tau] for `problem`, with
  // the warm start as x when x is empty: what the solver sees, exposed for gradient checks.
  // Returns NaN and sets `message` when the problem is invalid.
  double objective(const OptimizationProblem& problem, Eigen::VectorXd& x, Eigen::VectorXd& grad,
                   std::string* message = nullptr);

  // The fine check (also used by callers on trajectories from elsewhere).
  TrajectoryCheck check(const Trajectory& trajectory, const DistanceField* field,
                        const DynamicLimits& limits) const;

 private:
  double evaluate(const Eigen::VectorXd& x, Eigen::VectorXd& grad, CostBreakdown* breakdown);
  // Validates the problem, builds the warm start into x and sizes every buffer; returns an error
  // message for an invalid problem, empty on success.
  std::string setup(const OptimizationProblem& problem, Eigen::VectorXd& x);

  OptimizerConfig config_;
  // Per-solve state, preallocated by optimize().
  MincoS3 minco_;
  ConstraintPoints points_;
  const OptimizationProblem* problem_ = nullptr;
  DynamicLimits limits_;
  PenaltyWeights weights_;
  int pieces_ = 0;
  int kappa_ = 0;
  Eigen::Matrix3Xd q_, gradQ_;
  Eigen::VectorXd T_, gradT_, gradTotalT_;
  Eigen::MatrixX3d gradC_;
};

}  // namespace gpa::traj
