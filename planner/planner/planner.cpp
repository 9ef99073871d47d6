#include "planner/planner/planner.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "planner/map/grid_path_search.hpp"

namespace gpa::planner {
namespace {

PlannerConfig prepared(PlannerConfig c) {
  if (const std::string e = validate(c); !e.empty())
    throw std::invalid_argument("planner config: " + e);
  c.optimizer.drone_radius += c.voxel_allowance;
  c.grid.inflation_radius = c.optimizer.drone_radius + c.optimizer.safety_margin;
  return c;
}

// A stage's wall time and the CPU time of the calling thread (POSIX CLOCK_THREAD_CPUTIME_ID).
class StageClock {
 public:
  StageClock() : wall0_(std::chrono::steady_clock::now()), cpu0_(threadCpuMs()) {}
  void stop(double& wall_ms, double& cpu_ms) const {
    cpu_ms = threadCpuMs() - cpu0_;
    wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0_)
                  .count();
  }

 private:
  static double threadCpuMs() {
    timespec t{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
  }
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_;
};

}  // namespace

std::string validate(const PlannerConfig& c) {
  if (std::string e = intent::validate(c.intent); !e.empty()) return "intent." + e;
  if (std::string e = map::validate(c.grid); !e.empty()) return "grid." + e;
  if (!(std::isfinite(c.window_lead) && c.window_lead >= 0.0 && c.window_lead <= 1.0))
    return "window_lead: must lie in [0, 1]";
  if (!(std::isfinite(c.voxel_allowance) && c.voxel_allowance >= 0.0))
    return "voxel_allowance: must not be negative";
  return {};
}

int moveWaypointsOffObstacles(std::vector<Eigen::Vector3d>& path, const map::Esdf& esdf,
                              double radius, double clearance) {
  int moved = 0;
  for (std::size_t i = 1; i + 1 < path.size(); ++i) {
    if (esdf.evaluate(path[i], 0.0).distance >= radius) continue;
    if (const std::optional<Eigen::Vector3d> clear =
            map::nearestVoxelWithClearance(esdf, path[i], clearance, 2.0 * clearance)) {
      path[i] = *clear;
      ++moved;
    }
  }
  return moved;
}

const char* toString(PlanStatus s) {
  switch (s) {
    case PlanStatus::kPlanned:
      return "planned";
    case PlanStatus::kHover:
      return "hover";
    case PlanStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

Planner::Planner(const PlannerConfig& config, const geometry::CameraModel& depth_camera,
                 const geometry::CameraModel& fpv_camera)
    : config_(prepared(config)),
      depth_camera_(depth_camera),
      fpv_camera_(fpv_camera),
      grid_(config_.grid),
      estimator_(config_.intent),
      optimizer_(config_.optimizer),
      bspline_(config_.bspline_config, config_.optimizer) {
  if (const std::string e = geometry::validate(depth_camera.intrinsics); !e.empty())
    throw std::invalid_argument("depth camera: " + e);
  if (const std::string e = geometry::validate(fpv_camera.intrinsics); !e.empty())
    throw std::invalid_argument("fpv camera: " + e);
}

Eigen::Vector3d Planner::windowCenter(const geometry::Pose& pose) const {
  Eigen::Vector3d heading = pose.orientation * Eigen::Vector3d::UnitX();
  heading.z() = 0.0;
  if (heading.norm() < 1e-6) return pose.position;
  return pose.position +
         config_.window_lead * config_.intent.target.perception_range * heading.normalized();
}

void Planner::moveWindow(const Eigen::Vector3d& center, bool lock) {
  grid_.moveTo(center);
  window_locked_ = window_locked_ || lock;
  esdf_stale_ = true;
}

map::IntegrationStats Planner::integrateDepth(const geometry::DepthImage& depth,
                                              const geometry::Pose& pose) {
  if (!window_locked_) grid_.moveTo(windowCenter(pose));
  esdf_stale_ = true;
  return grid_.integrate(depth, depth_camera_, pose);
}

std::size_t Planner::markOccupied(const std::vector<Eigen::Vector3f>& points) {
  esdf_stale_ = true;
  return grid_.markOccupied(points);
}

std::size_t Planner::markFree(const std::vector<Eigen::Vector3i>& voxels) {
  esdf_stale_ = true;
  return grid_.markFree(voxels);
}

Plan Planner::replan(const ReplanRequest& r) {
  if (!r.depth) throw std::invalid_argument("replan: no depth frame");
  if (r.gaze.has_value() == r.rc.has_value())
    throw std::invalid_argument("replan: give either gaze or rc");
  if (!r.start.allFinite()) throw std::invalid_argument("replan: start state not finite");
  Plan plan;
  plan.desired_speed =
      intent::desiredSpeed(r.throttle, config_.intent.throttle);  // throws outside [0, 1]

  const StageClock esdf_clock;
  if (esdf_stale_) {
    // Of the virtual floor's (ceiling's) layers the ESDF keeps two, its half-space the rest:
    // the same field above the floor, for a fifth fewer voxels at the usual 1 m of altitude.
    grid_.extractOccupancy(occupancy_, 2);
    esdf_.compute(occupancy_, workers_);
    esdf_stale_ = false;
  }
  esdf_clock.stop(plan.esdf_ms, plan.esdf_cpu_ms);

  // The intent rays leave the drone as it is now; Algorithm 1 reads the frame where it was taken.
  const StageClock intent_clock;
  plan.intent =
      r.gaze
          ? estimator_.fromGaze(*r.gaze, fpv_camera_, depth_camera_, r.depth_pose, *r.depth, &esdf_)
          : estimator_.fromRc(*r.rc, depth_camera_, r.depth_pose, *r.depth, &esdf_, r.rc_heading);
  intent_clock.stop(plan.intent_ms, plan.intent_cpu_ms);
  if (!plan.intent.valid) {
    plan.reason = plan.intent.reason;
    return plan;
  }
  if (!(plan.desired_speed > 0.0)) {
    plan.reason = "throttle in the dead zone";
    return plan;
  }
  traj::OptimizationProblem problem;
  problem.start = r.start;
  problem.target = plan.intent.target.point;
  // The warm start: the topological path (start, waypoints, local target). Algorithm 1 sees only
  // the depth image, so a leg may cross what the map holds beside or behind the view (a pillar
  // passed a moment ago); such a leg is replaced by the A* polyline between its ends on the
  // inflated grid (EGO-Planner's reason for A*: the ESDF pushes a path that pierces a thin
  // obstacle along itself, not around it).
  std::vector<Eigen::Vector3d> path = plan.intent.path.path;
  if (path.size() >= 2) path.front() = r.start.col(0);
  plan.moved_waypoints = moveWaypointsOffObstacles(path, esdf_, config_.optimizer.drone_radius,
                                                   config_.grid.inflation_radius + 1e-6);
  std::vector<Eigen::Vector3d> warm;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    warm.push_back(path[i]);
    if (map::segmentFree(grid_, path[i], path[i + 1])) continue;
    const map::GridPathResult search =
        map::searchGridPath(grid_, path[i], path[i + 1], config_.search);
    if (search.status != map::GridPathStatus::kFound) continue;
    warm.insert(warm.end(), search.path.begin() + 1, search.path.end() - 1);
    ++plan.searched_legs;
  }
  if (!path.empty()) warm.push_back(path.back());
  if (warm.size() > 2) problem.path.assign(warm.begin() + 1, warm.end() - 1);
  problem.desired_speed = plan.desired_speed;
  // v of Eq. 3: the end of the free intent ray, apart from the trajectory's end where a surface
  // stops the ray (the end stands off it; v is what is to be seen).
  problem.visibility_target = plan.intent.target.visibility_point;
  problem.field = &esdf_;
  const StageClock optimize_clock;
  plan.result = config_.bspline ? bspline_.optimize(problem) : optimizer_.optimize(problem);
  optimize_clock.stop(plan.optimize_ms, plan.optimize_cpu_ms);
  plan.optimized = true;
  if (plan.result.status == traj::OptimizerStatus::kInvalidInput)
    throw std::invalid_argument("replan: " + plan.result.message);
  if (plan.result.status == traj::OptimizerStatus::kInfeasible) {
    plan.status = PlanStatus::kFailed;
    plan.reason = plan.result.message.empty() ? "no safe trajectory" : plan.result.message;
    return plan;
  }
  plan.status = PlanStatus::kPlanned;
  return plan;
}

}  // namespace gpa::planner
