// EGO-Planner's v1 optimiser on a uniform cubic B-spline (Zhou et al., RA-L 2021), the baseline
// of the paper's speed-keeping comparison (Sec. VI-B), behind the same problem, map and post-check
// as our optimiser:
//   1. the warm-start polyline (start, topological path, target) sampled every control_spacing
//      of arc and fitted (UniformBspline::fit) with the drone's state at the start and rest at
//      the end; the knot span ts = spacing / desired speed, the per-axis limit
//      v_max = speed_margin x desired speed (EGO-Planner's ts = 0.4 m / v_max x 1.2: it cruises
//      at about v_max / 1.2, here the desired speed);
//   2. the rebound stage: L-BFGS on all but the first and last three control points over
//      bsplineCost (smoothness, clearance, per-axis feasibility); the clearance is counted from
//      the obstacles inflated by the drone's radius and the safety margin, the clearance our
//      optimiser's J_c asks for (the same error budget for both arms);
//   3. if a velocity or acceleration point exceeds its limit by more than 5 %, the time is
//      lengthened by ratio = max(v / v_max, sqrt(a / a_max)) (never shortened), the stretched
//      curve refitted from the drone's state, and refined: smoothness + feasibility + an
//      anisotropic fitness to the stretched curve (moving along its tangent 25 times cheaper
//      than across it) + the clearance term (EGO-Planner's refine has none; without it the
//      refitted curve cuts back into the obstacles the rebound stage had cleared);
//   4. the post-check of TrajectoryOptimizer (clearance, the vehicle's limits); on a collision
//      the rebound stage runs again from where it ended with lambda_c doubled, up to 3 times.
#pragma once

#include "planner/traj/bspline_cost.hpp"
#include "planner/traj/lbfgs.hpp"
#include "planner/traj/trajectory_optimizer.hpp"
#include "planner/traj/uniform_bspline.hpp"

namespace gpa::traj {

struct BsplineOptimizerConfig {
  double control_spacing = 0.4;  // m of arc between samples of the warm start
  double speed_margin = 1.2;     // v_max per axis = this x the desired speed
  BsplineCostConfig cost;        // lambda_s 1, lambda_c 0.5, lambda_f 0.1, s_f 0.5 m, a_max 6
  double feasibility_tolerance = 1.05;
  int collision_restarts = 3;  // a post-check that finds a collision re-runs the rebound stage
                               // with lambda_c doubled, at most this often (EGO-Planner's loop)
  double fitness = 1.0;        // lambda of the refine stage's fitness term
  double fitness_tangent = 1.0 / 25;  // its weight along the curve's tangent (across: 1)
  lbfgs::Parameters solver = [] {
    lbfgs::Parameters p;
    p.memory = 16;
    p.g_epsilon = 0.0;
    p.past = 3;
    p.delta = 1e-3;
    p.max_iterations = 200;
    return p;
  }();
};

class BsplineOptimizer {
 public:
  // `check` is the post-check's config (drone radius, vehicle limits, the check's spacing).
  explicit BsplineOptimizer(BsplineOptimizerConfig config = {}, OptimizerConfig check = {});

  // The problem's visibility target is ignored (EGO-Planner has no J_vis).
  OptimizationResult optimize(const OptimizationProblem& problem) const;

 private:
  // The refine stage: smoothness + feasibility + clearance (on `field`) + the anisotropic
  // fitness to `reference` (the curve's points at its knots before the time was lengthened).
  void refine(std::vector<Eigen::Vector3d>& q, const std::vector<Eigen::Vector3d>& reference,
              double ts, const BsplineCostConfig& cost, const DistanceField* field) const;

  BsplineOptimizerConfig config_;
  OptimizerConfig check_config_;
};

}  // namespace gpa::traj
