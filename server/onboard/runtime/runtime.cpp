#include "server/onboard/runtime/runtime.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "planner/traj/minco.hpp"

namespace gpa::runtime {
namespace {

double yawOf(const Eigen::Quaterniond& q) {
  return std::atan2(2.0 * (q.w() * q.z() + q.x() * q.y()),
                    1.0 - 2.0 * (q.y() * q.y() + q.z() * q.z()));
}

RuntimeConfig validated(const RuntimeConfig& c) {
  if (const std::string e = validate(c); !e.empty())
    throw std::invalid_argument("runtime config: " + e);
  return c;
}

}  // namespace

std::string validate(const RuntimeConfig& c) {
  if (std::string e = planner::validate(c.planner); !e.empty()) return "planner." + e;
  if (std::string e = traj::validate(c.yaw); !e.empty()) return "yaw." + e;
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.stale_input_s)) return "stale_input_s: must be positive";
  if (!positive(c.plan_deadline_s)) return "plan_deadline_s: must be positive";
  if (!(std::isfinite(c.check_horizon_s) && c.check_horizon_s >= 0.0))
    return "check_horizon_s: must not be negative";
  if (!positive(c.check_spacing_s)) return "check_spacing_s: must be positive";
  if (!positive(c.brake_deceleration)) return "brake_deceleration: must be positive";
  if (!positive(c.lost_input_stop_s)) return "lost_input_stop_s: must be positive";
  if (!positive(c.new_fixation_px)) return "new_fixation_px: must be positive";
  if (!positive(c.escape_speed)) return "escape_speed: must be positive";
  if (!positive(c.tracking_allowance)) return "tracking_allowance: must be positive";
  return {};
}

traj::Trajectory brakeTrajectory(const link::TrajectorySetpoint& s,
                                 std::initializer_list<double> decelerations,
                                 const std::function<bool(const traj::Trajectory&)>& clear) {
  // A minimum-jerk stop along the current velocity: one MINCO piece from (p, v, a) to rest,
  // T = 2 v / a_brake (the stop of a constant deceleration), covering v T / 2 = v^2 / a_brake.
  const double speed = s.velocity.norm();
  traj::BoundaryState head, tail = traj::BoundaryState::Zero();
  head << s.position, s.velocity, s.acceleration;
  traj::Trajectory stop;
  for (const double a : decelerations) {
    const double T = std::max(0.3, 2.0 * speed / a);
    tail.col(0) = s.position + 0.5 * T * s.velocity;
    traj::MincoS3 minco;
    minco.reset(head, tail, 1);
    minco.setParameters(Eigen::Matrix3Xd(3, 0), Eigen::VectorXd::Constant(1, T));
    stop = minco.trajectory();
    if (clear(stop)) break;
  }
  return stop;
}

std::optional<traj::Trajectory> escapeTrajectory(const Eigen::Vector3d& p,
                                                 const traj::DistanceSample& d, double wanted,
                                                 double speed) {
  if (!d.in_domain || d.distance >= wanted || d.gradient.norm() < 1e-6) return std::nullopt;
  const double distance = std::min(1.0, wanted - d.distance);
  const double T = std::max(
      1.0, 1.875 * distance / speed);  // a rest-to-rest min-jerk move peaks at 1.875x its mean
  traj::BoundaryState head = traj::BoundaryState::Zero(), tail = traj::BoundaryState::Zero();
  head.col(0) = p;
  tail.col(0) = p + distance * d.gradient.normalized();
  traj::MincoS3 minco;
  minco.reset(head, tail, 1);
  minco.setParameters(Eigen::Matrix3Xd(3, 0), Eigen::VectorXd::Constant(1, T));
  return minco.trajectory();
}

const char* toString(Mode m) {
  switch (m) {
    case Mode::kHover:
      return "hover";
    case Mode::kFlying:
      return "flying";
    case Mode::kBraking:
      return "braking";
  }
  return "unknown";
}

Runtime::Runtime(const RuntimeConfig& config, link::Vehicle& vehicle, link::DepthCamera& depth,
                 const geometry::CameraModel& fpv, link::ThrottleSource& throttle,
                 link::GazeSource* gaze, SticksSource* sticks)
    : config_(validated(config)),
      vehicle_(vehicle),
      depth_camera_(depth),
      throttle_(throttle),
      gaze_(gaze),
      sticks_(sticks),
      planner_(config_.planner, depth.model(), fpv),
      filter_(config_.planner.intent.filter),
      yaw_(config_.yaw),
      rc_frame_(config_.planner.intent.rc) {
  if ((gaze == nullptr) == (sticks == nullptr))
    throw std::invalid_argument("runtime: give either a gaze source or a sticks source");
}

link::TrajectorySetpoint Runtime::sample(double now) const {
  link::TrajectorySetpoint s;
  s.t = now;
  if (mode_ == Mode::kHover || trajectory_.pieceCount() == 0) {
    s.position = hold_;
    return s;
  }
  const double duration = trajectory_.duration();
  const double tau = std::clamp(now - trajectory_t0_, 0.0, duration);
  s.position = trajectory_.position(tau);
  if (tau < duration) {
    s.velocity = trajectory_.velocity(tau);
    s.acceleration = trajectory_.acceleration(tau);
    s.jerk = trajectory_.jerk(tau);
  }  // at the end: at rest (a quintic's end jerk is not zero, and would turn the drone)
  return s;
}

void Runtime::hover(double now, const std::string& why) {
  hold_ = sample(now).position;
  trajectory_ = {};
  mode_ = Mode::kHover;
  mode_reason_ = why;
}

bool fliesOnAfterFailure(const RuntimeConfig& c, planner::PlanStatus status, Mode mode,
                         double since_last_plan_s, bool ahead_clear) {
  return c.fly_on_after_failure && status == planner::PlanStatus::kFailed &&
         mode == Mode::kFlying && since_last_plan_s <= c.plan_deadline_s && ahead_clear;
}

void Runtime::brake(double now, const std::string& why, double within_s) {
  const link::TrajectorySetpoint s = sample(now);
  ++stats_.brakes;
  const double speed = s.velocity.norm();
  if (speed < 0.05) {
    hover(now, why);
    return;
  }
  const double hardest = std::max(config_.brake_deceleration, config_.planner.optimizer.limits.a);
  // brakeTrajectory's stop lasts 2 v / a.
  const double gentle = std::min(
      hardest, std::max(config_.brake_deceleration, within_s > 0.0 ? 2.0 * speed / within_s : 0.0));
  trajectory_ =
      brakeTrajectory(s, {gentle, 0.5 * (gentle + hardest), hardest},
                      [&](const traj::Trajectory& t) { return isClear(t, 0.0, t.duration()); });
  trajectory_t0_ = now;
  mode_ = Mode::kBraking;
  mode_reason_ = why;
}

bool Runtime::isClear(const traj::Trajectory& trajectory, double tau0, double tau1) const {
  // The optimiser's post-check rule: the drone radius, or where the drone already is when the map
  // puts it nearer (it may leave, never come nearer).
  const traj::DistanceSample start = planner_.esdf().evaluate(trajectory.position(tau0), 0.0);
  const double radius = planner_.config().optimizer.drone_radius;  // with the voxel allowance
  const double required = start.in_domain ? std::min(radius, start.distance - 0.01) : radius;
  tau1 = std::min(tau1, trajectory.duration());
  for (double tau = tau0; tau <= tau1 + 1e-12; tau += config_.check_spacing_s) {
    const traj::DistanceSample d = planner_.esdf().evaluate(trajectory.position(tau), 0.0);
    if (d.in_domain && d.distance < required) return false;
  }
  return true;
}

void Runtime::escape(double now) {
  // Hovering where the newest map leaves less than the planner's clearance (a tree seen late, at
  // the side): no plan can start here, so move straight out along the distance field's gradient,
  // slowly, to the clearance plus 5 cm, and plan again from there.
  const traj::OptimizerConfig& o = planner_.config().optimizer;
  const std::optional<traj::Trajectory> way =
      escapeTrajectory(hold_, planner_.esdf().evaluate(hold_, 0.0),
                       o.drone_radius + o.safety_margin + 0.05, config_.escape_speed);
  if (!way || !isClear(*way, 0.0, way->duration())) return;
  trajectory_ = *way;
  trajectory_t0_ = now;
  mode_ = Mode::kBraking;  // a scripted move that ends in a hover, like a brake
  mode_reason_ = "moving clear of an obstacle";
  ++stats_.escapes;
}

bool Runtime::trajectoryAheadIsClear(double now) const {
  const double tau0 = std::max(0.0, now - trajectory_t0_);
  return isClear(trajectory_, tau0, tau0 + config_.check_horizon_s);
}

void Runtime::suspend(const std::string& why) {
  trajectory_ = {};
  mode_ = Mode::kHover;
  mode_reason_ = why;
  have_focus_ = false;
  started_ = false;
  rc_frame_.reset();
}

void Runtime::tick(double now) {
  if (!started_) {
    const link::VehicleState s = vehicle_.state();
    hold_ = s.position;
    yaw_.reset(yawOf(s.attitude));
    setpoint_.t = now;
    started_ = true;
    mode_reason_ = "starting";  // (again, after a suspension: its reason no longer holds)
  }
  const double dt = std::max(0.0, now - setpoint_.t);

  // 1. Sensors and inputs.
  bool new_depth = false, new_intent = false;
  if (std::optional<link::DepthFrame> f = depth_camera_.poll(now)) {
    try {
      planner_.integrateDepth(f->image, f->pose);
      depth_ = std::move(*f);
      new_depth = true;
      ++stats_.depth_frames;
    } catch (const std::invalid_argument& e) {  // a malformed frame is dropped, never fatal
      ++stats_.bad_depth_frames;
      stats_.last_error = std::string("depth frame: ") + e.what();
    }
  }
  if (gaze_) {
    for (const intent::GazeSample& s : gaze_->poll(now)) {
      filter_.add(s);
      ++stats_.gaze_samples;
    }
    gaze_estimate_ = filter_.estimate(now);
    new_intent = gaze_estimate_.state != intent::GazeState::kLost &&
                 (gaze_estimate_.pixel - last_planned_fixation_).norm() > config_.new_fixation_px;
  } else if (std::optional<intent::RcSticks> s = sticks_->poll(now)) {
    sticks_sample_ = s;
    sticks_t_ = now;
    rc_heading_ = rc_frame_.update(*s, yawOf(vehicle_.state().attitude));
  }
  if (std::optional<link::ThrottleSample> t = throttle_.poll(now)) throttle_sample_ = t;

  // 2. The input watchdogs.
  const bool throttle_fresh =
      throttle_sample_ && now - throttle_sample_->t <= config_.stale_input_s;
  const bool intent_fresh =
      gaze_ ? gaze_estimate_.state != intent::GazeState::kLost
            : sticks_sample_.has_value() && now - sticks_t_ <= config_.stale_input_s;
  if (mode_ == Mode::kFlying && (!throttle_fresh || !intent_fresh)) {
    brake(now, !throttle_fresh ? "throttle stale" : (gaze_ ? "gaze lost" : "sticks stale"),
          config_.lost_input_stop_s);
  }

  // 3. Replan at a new depth frame or a new fixation.
  if (depth_ && throttle_fresh && intent_fresh && (new_depth || new_intent)) {
    link::TrajectorySetpoint head = sample(now);  // continuity with what is being flown ...
    // ... unless the vehicle is farther from it than the tracking allowance: the plan's clearance
    // is the reference's, so it starts where the vehicle is, at its velocity.
    const link::VehicleState vehicle = vehicle_.state();
    if (mode_ == Mode::kFlying &&
        (vehicle.position - head.position).norm() > config_.tracking_allowance) {
      head.position = vehicle.position;
      head.velocity = vehicle.velocity;
    }
    planner::ReplanRequest request;
    request.start << head.position, head.velocity, head.acceleration;
    request.depth = &depth_->image;
    request.depth_pose = depth_->pose;
    request.throttle = std::clamp(throttle_sample_->value, 0.0, 1.0);
    if (gaze_) {
      request.gaze = gaze_estimate_;
    } else {
      request.rc = sticks_sample_;
      request.rc_heading = rc_heading_;
    }
    ReplanRecord record;
    record.t = now;
    if (gaze_) record.gaze_age = now - gaze_estimate_.t;
    record.depth_age = now - depth_->t;
    // The fixation this replan answers (planned or not: a failed one is retried at the next depth
    // frame, not at every tick).
    if (gaze_) last_planned_fixation_ = gaze_estimate_.pixel;
    last_inputs_ = ReplanInputs{now, request, *depth_};
    last_inputs_->request.depth = nullptr;  // (the copy's frame is last_inputs_->depth)
    try {
      planner::Plan plan = planner_.replan(request);
      record.status = plan.status;
      record.reason = plan.reason;
      record.esdf_ms = plan.esdf_ms;
      record.intent_ms = plan.intent_ms;
      record.optimize_ms = plan.optimize_ms;
      record.esdf_cpu_ms = plan.esdf_cpu_ms;
      record.intent_cpu_ms = plan.intent_cpu_ms;
      record.optimize_cpu_ms = plan.optimize_cpu_ms;
      record.cpu_ms = plan.esdf_cpu_ms + plan.intent_cpu_ms + plan.optimize_cpu_ms;
      record.iterations = plan.optimized ? plan.result.iterations : 0;
      record.desired_speed = plan.desired_speed;
      record.searched_legs = plan.searched_legs;
      record.moved_waypoints = plan.moved_waypoints;
      if (plan.intent.valid) {
        record.target_range = (plan.intent.target.point - head.position).norm();
        record.target_moved = plan.intent.target.moved;
        record.target_passed = plan.intent.target.passed;
      }
      if (plan.optimized) {
        record.restarts = plan.result.restarts;
        record.head_clearance = plan.result.check.head_clearance;
        record.min_clearance = plan.result.check.min_clearance;
      }
      ++stats_.replans;
      if (plan.status == planner::PlanStatus::kPlanned) {
        ++stats_.planned;
        trajectory_ = plan.result.trajectory;
        trajectory_t0_ = now;
        mode_ = Mode::kFlying;
        mode_reason_.clear();
        last_plan_ok_t_ = now;
        focus_ = plan.intent.target.point;
        have_focus_ = true;
      } else {
        (plan.status == planner::PlanStatus::kHover ? stats_.hovers : stats_.failures)++;
        if (fliesOnAfterFailure(config_, plan.status, mode_, now - last_plan_ok_t_,
                                mode_ == Mode::kFlying && trajectoryAheadIsClear(now))) {
          ++stats_.flown_on;  // step 4 below still brakes at the deadline or a predicted collision
        } else if (mode_ == Mode::kFlying) {
          brake(now, plan.reason);
        } else if (mode_ == Mode::kHover && plan.status == planner::PlanStatus::kFailed) {
          escape(now);
        }
      }
      last_plan_ = std::move(plan);
    } catch (const std::invalid_argument& e) {
      record.status = planner::PlanStatus::kFailed;
      record.reason = e.what();
      ++stats_.failures;
      if (mode_ == Mode::kFlying) brake(now, e.what());
    }
    if (stats_.history.size() < stats_.max_history) stats_.history.push_back(record);
  }

  // 4. The plan deadline and the collision check of the trajectory ahead.
  if (mode_ == Mode::kFlying && now - last_plan_ok_t_ > config_.plan_deadline_s)
    brake(now, "no new plan in time");
  if (mode_ == Mode::kFlying && !trajectoryAheadIsClear(now))
    brake(now, "collision predicted on the trajectory");
  if (mode_ == Mode::kBraking && now - trajectory_t0_ >= trajectory_.duration())
    hover(now, mode_reason_);

  // 5. The setpoint, with the yaw facing the topology.
  setpoint_ = sample(now);
  const double desired =
      have_focus_ ? traj::topologyYaw(setpoint_.position, focus_, yaw_.yaw(), config_.yaw)
                  : yaw_.yaw();
  setpoint_.yaw = yaw_.step(dt, desired);
  setpoint_.yaw_rate = yaw_.rate();
  if (const std::string e = link::validate(setpoint_); !e.empty()) {
    // Never send a malformed setpoint: hold where the last good one was.
    stats_.last_error = "setpoint: " + e;
    hold_ = vehicle_.state().position;
    mode_ = Mode::kHover;
    mode_reason_ = stats_.last_error;
    trajectory_ = {};
    setpoint_ = sample(now);
    setpoint_.yaw = yaw_.yaw();
  }
  vehicle_.command(setpoint_);
}

}  // namespace gpa::runtime
