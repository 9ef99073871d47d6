#include "server/onboard/session/publishers.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>
#include <vector>

#include "server/onboard/session/flight_controller_messages.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::session {

Publishers::Publishers(const Sink& sink, const Wanted& wanted, VideoThread& video, Mapper& mapper)
    : sink_(sink), wanted_(wanted), video_(video), mapper_(mapper) {}

void Publishers::event(const Flight& f, const std::string& kind, const std::string& message) {
  sink_(Topic::kSessionEvents, f.ns(f.t), sessionEventJson(f.t, kind, message));
}

void Publishers::idle(const Flight& f) {
  state(f);
  if (f.fpv) {
    if (std::optional<link::FpvFrame> real = f.fpv->poll(f.t)) frame(f, std::move(real));
  } else {
    frame(f);
  }
  scene(f);
}

void Publishers::state(const Flight& f) {
  const link::VehicleState s = f.vehicle.state();
  VehicleStateMessage m;
  m.t = f.t;
  m.p = s.position;
  m.v = s.velocity;
  m.q = s.attitude;
  m.throttle = f.last_throttle;
  m.desired_speed = f.recorder.samples().back().desired_speed;
  m.mode = runtime::toString(f.runtime->mode());
  m.mode_reason = f.runtime->modeReason();
  m.run_state = toString(f.state);
  m.scenario = f.scenario->name;
  m.flight = f.flight;
  m.intent = sim::toString(f.options.intent);
  m.perception_aware = f.options.perception_aware;
  m.clearance = f.recorder.clearance();
  const std::uint64_t ns = f.ns(f.t);
  sink_(Topic::kVehicleState, ns, vehicleStateJson(m));
  sink_(Topic::kTf, ns, frameTransformJson(ns, "world", "body", s.position, s.attitude));
}

void Publishers::frame(const Flight& f, std::optional<link::FpvFrame> real) {
  if (!wants(Topic::kFpvImage) && !wants(Topic::kFpvAnnotations)) return;
  const link::VehicleState s = f.vehicle.state();
  FrameRequest r;
  r.scenario = f.scenario;
  r.t = f.t;
  r.ns = f.ns(f.t);
  r.pose.position = s.position;
  r.pose.orientation = s.attitude;
  if (real) {
    r.t = real->t;
    r.ns = f.ns(std::max(0.0, real->t));
    r.pose = real->pose;
    r.image = std::move(real->image);
  }
  r.raw_gaze = f.inputs.lastGaze();
  if (r.raw_gaze && f.t - r.raw_gaze->t > 0.5) r.raw_gaze.reset();  // an old sample is no gaze
  r.fixation = f.runtime->filteredGaze();
  r.fixation_window = f.runtime->config().planner.intent.filter.window;
  if (const auto& plan = f.runtime->lastPlan();
      plan && plan->intent.valid && f.runtime->mode() == runtime::Mode::kFlying) {
    r.waypoints = plan->intent.path.waypoints;
    r.local_target = plan->intent.target.point;
  }
  const traj::Trajectory& traj = f.runtime->trajectory();
  if (traj.pieceCount() > 0) {
    const double tau0 = std::clamp(f.t - f.runtime->trajectoryStart(), 0.0, traj.duration());
    const double tau1 = std::min(traj.duration(), tau0 + 3.0);
    for (double tau = tau0; tau <= tau1 + 1e-9; tau += 0.05)
      r.trajectory.push_back(traj.position(std::min(tau, tau1)));
  }
  video_.submit(std::move(r));
}

PlanStatsMessage planStatsOf(const runtime::ReplanRecord& r, const runtime::Runtime& runtime,
                             bool newest) {
  PlanStatsMessage m;
  m.t = r.t;
  m.status = planner::toString(r.status);
  m.reason = r.reason;
  m.iterations = r.iterations;
  m.restarts = r.restarts;
  m.searched_legs = r.searched_legs;
  m.esdf_ms = r.esdf_ms;
  m.intent_ms = r.intent_ms;
  m.optimize_ms = r.optimize_ms;
  m.cpu_ms = r.cpu_ms;
  m.esdf_cpu_ms = r.esdf_cpu_ms;
  m.intent_cpu_ms = r.intent_cpu_ms;
  m.optimize_cpu_ms = r.optimize_cpu_ms;
  m.desired_speed = r.desired_speed;
  m.target_range = r.target_range;
  m.target_moved = r.target_moved;
  m.head_clearance = r.head_clearance;
  m.min_clearance = r.min_clearance;
  m.gaze_age = r.gaze_age;
  m.depth_age = r.depth_age;
  const auto& plan = runtime.lastPlan();
  if (newest && plan && plan->optimized) {
    const traj::CostBreakdown& c = plan->result.cost;
    m.energy = c.energy;
    m.time = c.time;
    m.feasibility = c.feasibility;
    m.collision = c.collision;
    m.visibility = c.visibility;
    m.uniformity = c.uniformity;
    m.speed = c.speed;
    m.duration = plan->result.trajectory.duration();
  }
  return m;
}

void Publishers::replans(Flight& f) {
  const auto& history = f.runtime->stats().history;
  for (; f.replans_seen < history.size(); ++f.replans_seen) {
    const runtime::ReplanRecord& r = history[f.replans_seen];
    // The newest: its cost terms.
    const bool newest = f.replans_seen + 1 == history.size();
    sink_(Topic::kPlanStats, f.ns(r.t), planStatsJson(planStatsOf(r, *f.runtime, newest)));
  }
}

void Publishers::course(Flight& f) {
  const eval::CourseResult& course = f.recorder.trackCourse();
  // A resolved element changes what the pilot flies through next: the scene says so at once,
  // not at its next 2 Hz update (half a second of looking at a ring already behind the drone).
  if (f.resolved_seen < course.resolved) scene(f);
  for (; f.resolved_seen < course.resolved; ++f.resolved_seen) {
    const eval::ElementResult& e = course.elements[static_cast<std::size_t>(f.resolved_seen)];
    const std::string id = f.scenario->world.primitive(e.primitive).id;
    char buf[160];
    if (e.success) {
      std::snprintf(buf, sizeof buf, "passed %s (%d of %d), %.2f m inside the edge", id.c_str(),
                    f.resolved_seen + 1, course.total, e.clearance);
    } else {
      std::snprintf(buf, sizeof buf, "missed %s (%d of %d), %.2f m outside the edge", id.c_str(),
                    f.resolved_seen + 1, course.total, -e.clearance);
    }
    event(f, "course", buf);
  }
}

void Publishers::scene(const Flight& f) {
  if (!wants(Topic::kScene)) return;
  SceneContent scene;
  scene.world = &f.scenario->world;
  scene.course = f.scenario->course;
  scene.next_element = f.recorder.course().resolved;
  if (f.recorder.course().resolved <
      static_cast<int>(f.scenario->course.size())) {  // (the course is brought up to date at 10 Hz)
    const int i = f.scenario->course[static_cast<std::size_t>(f.recorder.course().resolved)];
    const sim::Aabb b = f.scenario->world.primitiveBounds(i);
    scene.next_id = f.scenario->world.primitive(i).id;
    // The opening's centre: rings and gates are symmetric about it.
    scene.next_center = 0.5 * (b.min + b.max);
  } else if (f.scenario->task.goal) {
    scene.next_id = "goal";
    scene.next_center = f.scenario->task.goal->position;
  }
  const Eigen::Vector3d p = f.vehicle.state().position;
  scene.voxels = mapper_.voxels(f.flight);
  if (const auto& plan = f.runtime->lastPlan(); plan && plan->intent.valid)
    scene.topology = plan->intent.path.path;
  const traj::Trajectory& traj = f.runtime->trajectory();
  for (double tau = 0.0; traj.pieceCount() > 0 && tau <= traj.duration(); tau += 0.05)
    scene.planned.push_back(traj.position(tau));
  scene.flown = f.flown;
  scene.flown.push_back(p);
  sink_(Topic::kScene, f.ns(f.t), sceneUpdateJson(f.ns(f.t), scene));
}

void Publishers::flightController(const Flight& f) {
  if (!f.flight_controller) return;
  sink_(Topic::kFlightController, f.ns(f.t),
        flightControllerJson(f.t, f.flight_controller->status()));
}

void Publishers::metrics(const Flight& f, long overruns) {
  const eval::CourseResult& course = f.recorder.course();
  SessionMetricsMessage m;
  m.t = f.t;
  m.scenario = f.scenario->name;
  m.flight = f.flight;
  m.passed = course.passed;
  m.resolved = course.resolved;
  m.total = course.total;
  m.collisions = f.recorder.collisions();
  m.min_clearance = f.recorder.minClearance();
  const eval::SpeedResult speed = eval::speed(f.recorder.samples());
  m.mean_speed = speed.mean;
  m.mean_desired_speed = speed.mean_desired;
  m.finish_time = eval::finishTime(course, f.scenario->task.goal, f.recorder.samples());
  m.distance = f.recorder.distance();
  const runtime::RuntimeStats& stats = f.runtime->stats();
  m.replans = stats.replans;
  m.planned = stats.planned;
  m.failures = stats.failures;
  m.brakes = stats.brakes;
  int recent = 0;
  double ms = 0.0;
  for (auto it = stats.history.rbegin(); it != stats.history.rend() && it->t > f.t - 5.0; ++it) {
    ++recent;
    ms += it->esdf_ms + it->intent_ms + it->optimize_ms;
  }
  const double window = std::min(5.0, f.t);
  m.replan_rate = window > 0.0 ? recent / window : 0.0;
  m.mean_solve_ms = recent > 0 ? ms / recent : 0.0;
  m.overruns = overruns;
  m.video_frames = video_.frames();
  if (f.options.intent == sim::OperatorKind::kGaze) {
    const PilotInputs::GazeActivity gaze = f.inputs.activity(f.t);
    m.gaze_rate = gaze.rate_hz;
    m.gaze_confidence = gaze.confidence;
    std::vector<double> ages;
    for (auto it = stats.history.rbegin(); it != stats.history.rend() && it->t > f.t - 5.0; ++it)
      if (it->gaze_age) ages.push_back(*it->gaze_age * 1e3);
    if (!ages.empty()) {
      std::nth_element(ages.begin(), ages.begin() + ages.size() / 2, ages.end());
      m.gaze_age_ms = ages[ages.size() / 2];
    }
    m.gaze_state = intent::toString(f.runtime->filteredGaze().state);
  }
  sink_(Topic::kSessionMetrics, f.ns(f.t), sessionMetricsJson(m));
}

}  // namespace gpa::session
