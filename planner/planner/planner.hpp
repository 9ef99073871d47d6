// The planner facade (planner/README.md, One replan): one replan = inputs -> Plan. It owns the
// local occupancy grid (fused from every depth frame, the window following the drone) and the ESDF
// refreshed per replan, and runs the gaze (or RC-only) intent, then the perception-aware optimiser
// from the drone's state to the local target through the topological path at the throttle's speed,
// with the local target as the visibility target. The runtime calls it on the vehicle; gpa-plan's
// replan mode calls the same code on a saved snapshot, so a replan can be reproduced offline.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/intent/intent.hpp"
#include "planner/map/esdf.hpp"
#include "planner/map/grid_path_search.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/traj/bspline_optimizer.hpp"
#include "planner/traj/optimizer_config.hpp"
#include "planner/traj/trajectory_optimizer.hpp"

namespace gpa::planner {

struct PlannerConfig {
  intent::IntentConfig intent;
  map::LocalGridConfig grid;  // its inflation_radius is set to the optimiser's radius + margin
  traj::OptimizerConfig optimizer;
  // The window's centre sits this fraction of the perception range ahead of the drone (along
  // its horizontal heading), so it covers the perception range ahead and some space behind.
  double window_lead = 0.5;
  // The ESDF measures to the centres of occupied voxels, and a surface may lie up to half a voxel
  // nearer: the optimiser keeps its drone radius plus this much from the map (0.05 m at the
  // default 0.1 m voxels), so that its clearance holds against the true surfaces.
  double voxel_allowance = 0.05;
  // A* for warm-start legs the map blocks (see replan). A step into unknown space costs the same
  // as one into space seen free: the legs end beside obstacles Algorithm 1 saw in one frame, and
  // a detour through seen space (the search's default factor 2) lengthens the warm start and
  // slows the flight, for no fewer failed replans (forest, 10 paired seeds).
  map::GridPathSearchConfig search = {.unknown_cost_factor = 1.0};
  // EGO-Planner's uniform B-spline optimiser instead of ours: the baseline of the paper's
  // speed-keeping comparison (Sec. VI-B), on the same map, intent and warm start.
  bool bspline = false;
  traj::BsplineOptimizerConfig bspline_config;
};
std::string validate(const PlannerConfig& config);

// Algorithm 1's waypoints lie beside a cluster's edge as the depth image shows it, at times nearer
// the obstacle than the post-check allows (the map's voxels reach up to one beyond the edge): the
// warm start then runs into the obstacle, and no A* leg can end there (A* runs on the inflated
// grid). Each inner waypoint of `path` (not its ends) whose field value is below `radius` moves to
// the nearest voxel centre whose exact value is at least `clearance`, within 2 clearance of it
// (map::nearestVoxelWithClearance), and stays where it is when there is none. The planner passes
// the drone radius and the inflation radius: a narrow opening's waypoint, clear of the radius
// though within the inflation, is not moved. Returns how many moved.
int moveWaypointsOffObstacles(std::vector<Eigen::Vector3d>& path, const map::Esdf& esdf,
                              double radius, double clearance);

enum class PlanStatus {
  kPlanned,  // a trajectory that passed the optimiser's post-check
  kHover,    // no intent (gaze lost, off the image, sticks centred) or no speed (throttle)
  kFailed,   // the optimiser found no safe trajectory (status infeasible)
};
const char* toString(PlanStatus status);

// What one replan needs: the drone's state, the intent input and the depth frame Algorithm 1
// runs on (normally the newest one fused); the intent's rays leave the drone as it was when that
// frame was taken.
struct ReplanRequest {
  traj::BoundaryState start = traj::BoundaryState::Zero();  // p, v, a
  std::optional<intent::FilteredGaze> gaze;                 // the gaze intent, or ...
  std::optional<intent::RcSticks> rc;                       // ... the RC-only baseline,
  std::optional<double> rc_heading;  // read about this heading (intent::RcFrameHold's), or none:
                                     // about depth_pose's
  double throttle = 0.0;             // 0..1
  const geometry::DepthImage* depth = nullptr;  // the frame for Algorithm 1 ...
  geometry::Pose depth_pose;                    // ... and the body pose it was taken at
};

struct Plan {
  PlanStatus status = PlanStatus::kHover;
  std::string reason;  // why hover or failed
  intent::Intent intent;
  double desired_speed = 0.0;
  traj::OptimizationResult result;  // valid when the optimiser ran
  bool optimized = false;
  // Each stage's wall time, and the CPU time the replanning thread spent in it: the planner's
  // work, which a busy machine's other processes do not inflate (threads lent by setWorkers are
  // not counted in it).
  double esdf_ms = 0.0, intent_ms = 0.0, optimize_ms = 0.0;
  double esdf_cpu_ms = 0.0, intent_cpu_ms = 0.0, optimize_cpu_ms = 0.0;
  int searched_legs = 0;    // warm-start legs the map blocked, replaced by A* polylines
  int moved_waypoints = 0;  // Algorithm 1's waypoints nearer than the radius, moved out
};

class Planner {
 public:
  // Throws std::invalid_argument on an invalid config or camera.
  Planner(const PlannerConfig& config, const geometry::CameraModel& depth_camera,
          const geometry::CameraModel& fpv_camera);
  const PlannerConfig& config() const { return config_; }

  // The window's centre for a body pose (see window_lead).
  Eigen::Vector3d windowCenter(const geometry::Pose& pose) const;
  // Moves the window (normally done by integrateDepth); `lock` keeps it there from then on.
  void moveWindow(const Eigen::Vector3d& center, bool lock = false);
  // Fuses one depth frame taken at `pose` (the window follows the pose unless locked). Throws
  // std::invalid_argument when the image does not match the depth camera.
  map::IntegrationStats integrateDepth(const geometry::DepthImage& depth,
                                       const geometry::Pose& pose);
  // Prior map points (world frame), marked occupied; returns how many fell in the window.
  std::size_t markOccupied(const std::vector<Eigen::Vector3f>& points);
  // Voxels (global indices) marked seen free, as a saved grid had them; returns how many fell in
  // the window.
  std::size_t markFree(const std::vector<Eigen::Vector3i>& voxels);

  // One replan (refreshes the ESDF first, when the grid changed since the last refresh: a replan
  // on a new fixation between depth frames reuses it). Throws std::invalid_argument on malformed
  // input (no depth frame, no intent input, throttle outside [0, 1]).
  Plan replan(const ReplanRequest& request);

  // Threads the caller lends to the ESDF refresh (the field is the same with or without them).
  void setWorkers(map::Workers workers) { workers_ = std::move(workers); }

  const map::LocalOccupancyGrid& grid() const { return grid_; }
  const map::Esdf& esdf() const { return esdf_; }
  const geometry::CameraModel& depthCamera() const { return depth_camera_; }
  const geometry::CameraModel& fpvCamera() const { return fpv_camera_; }

 private:
  PlannerConfig config_;
  geometry::CameraModel depth_camera_, fpv_camera_;
  map::LocalOccupancyGrid grid_;
  map::Esdf esdf_;
  map::Workers workers_;
  map::BinaryOccupancy occupancy_;
  intent::IntentEstimator estimator_;
  traj::TrajectoryOptimizer optimizer_;
  traj::BsplineOptimizer bspline_;
  bool window_locked_ = false;
  bool esdf_stale_ = true;  // the grid changed since the ESDF was computed
};

}  // namespace gpa::planner
