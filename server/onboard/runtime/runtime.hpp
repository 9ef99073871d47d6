// The onboard runtime (server/README.md, The runtime): one tick polls the sensors and the
// operator's inputs, fuses each new depth frame, filters the gaze, replans at every new depth frame
// or new fixation (whichever comes first), checks the trajectory ahead against the newest map, and
// streams the trajectory setpoint and the topology-facing yaw to the vehicle. Watchdogs: stale
// gaze or throttle (> 300 ms, then at rest within 0.6 s), a failed plan (unless the current
// trajectory may fly on: fliesOnAfterFailure), no plan for too long, or a predicted collision on
// the current trajectory lead to a controlled brake and hover, never to flying on blind. A hover
// the map puts within an obstacle's reach (where no plan can start) moves slowly out of it.
// The clock and the thread are the caller's, and a replan runs inside the tick: gpa-eval's trials
// (server/offline/eval/trial.cpp) and the tests tick it as fast as possible in a fixed order
// (deterministic); gpa-server's session (server/onboard/session/session.cpp) ticks it on its
// control thread, paced to the wall clock (or as fast as possible with --fast).
#pragma once

#include <functional>
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "planner/intent/rc_intent.hpp"
#include "planner/planner/planner.hpp"
#include "planner/traj/polynomial_trajectory.hpp"
#include "planner/traj/yaw.hpp"

namespace gpa::runtime {

struct RuntimeConfig {
  planner::PlannerConfig planner;
  traj::YawConfig yaw;
  double stale_input_s = 0.3;    // gaze or throttle older than this: brake and hover
  double plan_deadline_s = 1.0;  // flying without a new successful plan this long: brake
  bool fly_on_after_failure =
      true;                       // a failed replan keeps the current trajectory while the
                                  // trajectory ahead stays clear of the newest map (checked at
                                  // every tick) and the deadline above has not passed; false:
                                  // brake at once (a failure in a cluttered forest is usually
                                  // one frame's squeeze, and every brake costs the operator speed)
  double check_horizon_s = 1.0;   // the trajectory ahead checked against the newest map, s
  double check_spacing_s = 0.02;  // s between checked points
  double brake_deceleration = 3.0;  // m/s^2 of the controlled brake (harder, up to the vehicle's
                                    // limit, when the map says the gentle one runs into something)
  double lost_input_stop_s = 0.6;   // s: a brake for stale gaze, throttle or sticks comes to rest
                                    // within this (harder than brake_deceleration when fast, up
                                    // to the vehicle's limit): nobody steers, so the drone hovers
                                    // within stale_input_s + this of the last sample
  double new_fixation_px = 20.0;    // a fixation that moved this far is a new gaze (replan)
  double escape_speed = 0.5;        // m/s, the peak of the move out of an obstacle's reach (below)
  // m: a replan starts from the reference being flown (continuity), unless the vehicle is farther
  // from it than this; then from the vehicle's position and velocity. The post-check clears the
  // reference by the drone radius, so a vehicle that has fallen behind or run ahead of it (a
  // tight turn at the tilt limit) must not be planned for as if it were on it.
  double tracking_allowance = 0.05;
};
std::string validate(const RuntimeConfig& config);

// The controlled stop from setpoint s (position, velocity, acceleration) along its velocity: a
// minimum-jerk MINCO piece to rest over v^2 / a, for the first deceleration a of the list whose
// stop `clear` accepts (the last one if none is).
traj::Trajectory brakeTrajectory(const link::TrajectorySetpoint& s,
                                 std::initializer_list<double> decelerations,
                                 const std::function<bool(const traj::Trajectory&)>& clear);
// The slow move out of an obstacle's reach from rest at p, where the distance field reads d: along
// d's gradient to `wanted` (at most 1 m), at `speed` m/s at most (and over at least 1 s). None
// when p already has the clearance, lies outside the field, or has no gradient.
std::optional<traj::Trajectory> escapeTrajectory(const Eigen::Vector3d& p,
                                                 const traj::DistanceSample& d, double wanted,
                                                 double speed);

enum class Mode { kHover, kFlying, kBraking };
const char* toString(Mode mode);

// Whether a replan that ended in `status` leaves the current trajectory flying (else the runtime
// brakes): only a failed plan (kHover means the operator's intent says stop), only when flying,
// with fly_on_after_failure, the last successful plan at most plan_deadline_s old and the
// trajectory ahead clear of the newest map.
bool fliesOnAfterFailure(const RuntimeConfig& config, planner::PlanStatus status, Mode mode,
                         double since_last_plan_s, bool ahead_clear);

struct ReplanRecord {
  double t = 0.0;
  planner::PlanStatus status = planner::PlanStatus::kHover;
  std::string reason;
  double esdf_ms = 0.0, intent_ms = 0.0, optimize_ms = 0.0;
  double cpu_ms = 0.0;  // the three stages' CPU time on the replanning thread (planner::Plan)
  double esdf_cpu_ms = 0.0, intent_cpu_ms = 0.0, optimize_cpu_ms = 0.0;  // cpu_ms by stage
  int iterations = 0;
  int restarts = 0;            // the optimiser's warm restarts after a failed post-check
  double target_range = 0.0;   // m from the drone to the local target (0 when no intent)
  double desired_speed = 0.0;  // m/s, from the throttle
  int searched_legs = 0;       // warm-start legs the map blocked, replaced by A* polylines
  int moved_waypoints = 0;     // Algorithm 1's waypoints nearer than the radius, moved out
  bool target_moved = false;   // the intent ray was blocked: the target stopped short (LocalTarget)
  int target_passed = 0;       // narrow obstacles the ray was let through
  double head_clearance = 0.0;  // m, the optimised trajectory's start from the map's obstacles
  double min_clearance = 0.0;   // m, and its whole path (the post-check's figures)
  // s from the capture of the newest gaze sample the fixation rests on to the replan (none in an
  // rc flight): with an eye tracker's own capture times, the whole latency of the eye's input.
  std::optional<double> gaze_age;
  // s from the capture of the depth frame the replan mapped to the replan: with a real camera's
  // capture times, the depth's whole latency.
  double depth_age = 0.0;
};

struct RuntimeStats {
  int depth_frames = 0, gaze_samples = 0, replans = 0, planned = 0, hovers = 0, failures = 0,
      brakes = 0;
  int bad_depth_frames = 0;  // dropped: they did not match the depth camera
  int escapes = 0;           // moves out of an obstacle's reach from a hover where no plan starts
  int flown_on = 0;          // failed replans after which the current trajectory flew on
  std::string last_error;    // the last dropped input, and why
  std::vector<ReplanRecord> history;  // every replan, in order (bounded by max_history)
  std::size_t max_history = 100000;
};

// What one replan was given (replan snapshots): the request, with its depth frame kept here
// (request.depth is null in the copy).
struct ReplanInputs {
  double t = 0.0;
  planner::ReplanRequest request;
  link::DepthFrame depth;
};

// The RC-only baseline's sticks (optional; when given instead of a gaze source, the runtime
// flies the RC method).
using link::SticksSource;

class Runtime {
 public:
  // `gaze` or `sticks` (exactly one) gives the intent. Throws std::invalid_argument on a bad
  // config.
  Runtime(const RuntimeConfig& config, link::Vehicle& vehicle, link::DepthCamera& depth,
          const geometry::CameraModel& fpv, link::ThrottleSource& throttle, link::GazeSource* gaze,
          SticksSource* sticks = nullptr);

  // One tick at time `now` (seconds, non-decreasing): call it at the control rate (100 Hz).
  void tick(double now);
  // Somebody else flies the vehicle (a flight controller outside the mode we steer in, a lost
  // link): the trajectory is dropped, the mode is hover for `why`, and the next tick starts afresh
  // from the vehicle's state then, as the first tick does. Nothing is commanded meanwhile.
  void suspend(const std::string& why);

  const RuntimeConfig& config() const {
    return config_;
  }  // as given (the planner's own is prepared from it)
  Mode mode() const { return mode_; }
  const std::string& modeReason() const { return mode_reason_; }  // why the last brake or hover
  const RuntimeStats& stats() const { return stats_; }
  const std::optional<planner::Plan>& lastPlan() const { return last_plan_; }
  const traj::Trajectory& trajectory() const { return trajectory_; }  // the one being flown
  double trajectoryStart() const { return trajectory_t0_; }
  const link::TrajectorySetpoint& lastSetpoint() const { return setpoint_; }
  const intent::FilteredGaze& filteredGaze() const { return gaze_estimate_; }
  const std::optional<link::ThrottleSample>& throttleSample() const {
    return throttle_sample_;
  }  // the newest
  const planner::Planner& planner() const { return planner_; }
  bool sticksIntent() const { return sticks_ != nullptr; }  // the RC-only baseline's (else gaze)
  // The newest replan's inputs (set at every replan; the planner's grid is the one it used until
  // the next depth frame is fused).
  const std::optional<ReplanInputs>& lastReplanInputs() const { return last_inputs_; }
  const std::optional<link::DepthFrame>& depthFrame() const { return depth_; }  // the newest one
  // Threads lent to the planner's ESDF refresh (results do not depend on them).
  void setWorkers(map::Workers workers) { planner_.setWorkers(std::move(workers)); }

 private:
  // The controlled stop; within_s > 0: to rest within that long (the brake's deceleration raised
  // to 2 v / within_s when that is harder, up to the vehicle's limit).
  void brake(double now, const std::string& why, double within_s = 0.0);
  void hover(double now, const std::string& why);
  void escape(double now);
  bool trajectoryAheadIsClear(double now) const;
  bool isClear(const traj::Trajectory& trajectory, double tau0, double tau1) const;
  link::TrajectorySetpoint sample(double now) const;

  RuntimeConfig config_;
  link::Vehicle& vehicle_;
  link::DepthCamera& depth_camera_;
  link::ThrottleSource& throttle_;
  link::GazeSource* gaze_;
  SticksSource* sticks_;
  planner::Planner planner_;
  intent::GazeFilter filter_;
  traj::YawTracker yaw_;

  std::optional<link::DepthFrame> depth_;  // the newest depth frame
  std::optional<link::ThrottleSample> throttle_sample_;
  std::optional<intent::RcSticks> sticks_sample_;
  intent::RcFrameHold rc_frame_;
  double rc_heading_ = 0.0;  // the heading sticks_sample_ is read about (rc_frame_'s)
  double sticks_t_ = -1e9;
  intent::FilteredGaze gaze_estimate_;
  Eigen::Vector2d last_planned_fixation_ = Eigen::Vector2d::Constant(-1e9);

  Mode mode_ = Mode::kHover;
  std::string mode_reason_ = "starting";
  traj::Trajectory trajectory_;  // flying: the plan; braking: the brake; hover: empty
  double trajectory_t0_ = 0.0;
  double last_plan_ok_t_ = 0.0;
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();   // hover position
  Eigen::Vector3d focus_ = Eigen::Vector3d::Zero();  // what the yaw faces
  bool have_focus_ = false;
  link::TrajectorySetpoint setpoint_;
  std::optional<planner::Plan> last_plan_;
  std::optional<ReplanInputs> last_inputs_;
  RuntimeStats stats_;
  bool started_ = false;
};

}  // namespace gpa::runtime
