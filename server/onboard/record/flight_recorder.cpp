#include "server/onboard/record/flight_recorder.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace gpa::eval {
namespace {

constexpr double kTickTolerance = 1e-9;  // s: a tick at a due time within this is at it

}  // namespace

std::string validate(const RecorderConfig& c) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.fpv_rate)) return "fpv_rate: must be positive";
  if (!(std::isfinite(c.settle_s) && c.settle_s >= 0.0)) return "settle_s: must not be negative";
  if (!positive(c.time_limit_s)) return "time_limit_s: must be positive";
  if (std::string e = validate(c.metrics); !e.empty()) return "metrics." + e;
  return {};
}

FlightRecorder::FlightRecorder(const sim::Scenario& scenario, const RecorderConfig& config)
    : scenario_(scenario), config_(config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("recorder config: " + e);
}

void FlightRecorder::start(double t, const Eigen::Vector3d& position, double yaw) {
  TraceSample rest;
  rest.t = t;
  rest.position = position;
  rest.yaw = yaw;
  if (!trace_.samples.empty()) distance_ += (position - trace_.samples.back().position).norm();
  trace_.samples.push_back(rest);
}

TickRecord FlightRecorder::tick(double t, const link::VehicleState& s,
                                const std::optional<link::ThrottleSample>& throttle, bool flying) {
  TraceSample sample;
  sample.t = t;
  sample.position = s.position;
  sample.velocity = s.velocity;
  if (throttle)
    sample.desired_speed =
        intent::desiredSpeed(std::clamp(throttle->value, 0.0, 1.0), config_.throttle);
  sample.flying = flying;
  const Eigen::Vector3d forward = s.attitude * Eigen::Vector3d::UnitX();
  sample.yaw = std::atan2(forward.y(), forward.x());
  if (!trace_.samples.empty()) distance_ += (s.position - trace_.samples.back().position).norm();
  trace_.samples.push_back(sample);

  TickRecord out;
  if (t + kTickTolerance >= next_view_) {
    next_view_ += 1.0 / config_.fpv_rate;
    FpvView view;
    view.t = t;
    view.pose.position = s.position;
    view.pose.orientation = s.attitude;
    trace_.views.push_back(view);
    out.view = true;
  }

  const sim::WorldDistance d = scenario_.world.signedDistance(s.position);
  out.clearance = d.distance - config_.metrics.drone_radius;
  out.primitive = d.primitive;
  clearance_ = out.clearance;
  if (!min_clearance_ || out.clearance < *min_clearance_) min_clearance_ = out.clearance;
  const bool contact = out.clearance < 0.0;
  if (contact && !in_contact_) {
    ContactEpisode e;
    e.start = t;
    e.primitive = d.primitive;
    e.min_clearance = out.clearance;
    contacts_.push_back(e);
    out.contact_began = true;
  } else if (contact) {
    contacts_.back().min_clearance = std::min(contacts_.back().min_clearance, out.clearance);
  } else if (in_contact_) {
    contacts_.back().end = t;
  }
  in_contact_ = contact;
  return out;
}

bool FlightRecorder::newPlan(int planned) {
  if (planned <= planned_seen_) return false;
  planned_seen_ = planned;
  return true;
}

void FlightRecorder::plan(double t, int target, const traj::Trajectory& trajectory) {
  PlannedPath path;
  path.t = t;
  path.target = target;
  if (trajectory.pieceCount() > 0) {
    const double duration = trajectory.duration();
    const int n = std::max(1, static_cast<int>(std::ceil(duration / 0.05)));
    for (int i = 0; i <= n; ++i) path.points.push_back(trajectory.position(duration * i / n));
  }
  trace_.plans.push_back(std::move(path));
}

const CourseResult& FlightRecorder::trackCourse() {
  course_ = eval::course(scenario_.world, scenario_.course, trace_.samples, config_.metrics);
  if (!finish_time_ && course_.complete()) {
    finish_time_ = eval::finishTime(course_, scenario_.task.goal, trace_.samples);
    if (finish_time_) done(trace_.samples.front().t + *finish_time_);
  }
  return course_;
}

void FlightRecorder::done(double t) {
  if (!done_at_) done_at_ = t;
}

std::string FlightRecorder::end(double t) const {
  if (done_at_ && t + kTickTolerance >= *done_at_ + config_.settle_s) return "finished";
  if (t + kTickTolerance >= config_.time_limit_s) return "time limit";
  return {};
}

TrialMetrics FlightRecorder::metrics() const {
  return computeMetrics(scenario_, trace_, config_.fpv_camera, config_.metrics);
}

}  // namespace gpa::eval
