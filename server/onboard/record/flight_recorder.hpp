// The record of one flight, fed tick by tick by the loop that flies it (a headless trial,
// eval::runTrial, or a live session): the trace the metrics are computed from, the contact
// episodes, the course as flown, and when the flight ends. A trial's report and a live flight's
// report are both computeMetrics over this trace, so they are computed by the same code.
//
// - Samples: one per control tick (tick()), plus, for a flight that starts at rest before its
//   first tick, that rest (start()).
// - FPV views: the body pose at the ticks where an FPV frame is due, every 1 / fpv_rate s from
//   the first tick (a tick is due when its t reaches the frame's time within 1e-9 s).
// - Plans: every successful replan's trajectory, sampled every ~0.05 s over its whole duration,
//   with the course element it was made for.
// - Contact: the true signed distance of the drone's centre minus drone_radius (surface to
//   surface) at every tick; an episode is a run of ticks below 0 (computeMetrics' collisions
//   over the same samples count the same runs).
// - The end: once the flight is done (done(t): the course flown, the goal reached), it settles
//   for settle_s and ends "finished"; else it ends "time limit" when the time limit passes (both
//   within 1e-9 s, so that whole ticks land on them).
//
// Single-threaded: the loop's thread only.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/intent/rc_intent.hpp"
#include "planner/traj/polynomial_trajectory.hpp"
#include "server/onboard/record/metrics.hpp"

namespace gpa::eval {

struct RecorderConfig {
  geometry::CameraModel fpv_camera;  // the views' camera (the metrics' first seen)
  double fpv_rate = 30.0;            // Hz of the FPV views kept
  double settle_s = 0.5;             // s flown on once the flight is done
  double time_limit_s = 120.0;       // s of simulation time
  intent::ThrottleConfig throttle;   // the throttle value -> the desired speed of a sample
  MetricsConfig metrics;             // drone_radius: the true one (without the map's allowance)
};
std::string validate(const RecorderConfig& config);  // empty when valid, else what is wrong

struct ContactEpisode {
  double start = 0.0;          // s, the first tick in contact
  std::optional<double> end;   // s, the first tick out of contact again; nullopt while in contact
  int primitive = -1;          // the world primitive nearest at the start (-1: none)
  double min_clearance = 0.0;  // m, the deepest point of the episode (negative)
  std::optional<double> duration() const {
    return end ? std::optional<double>(*end - start) : std::nullopt;
  }
};

// What one tick left, for a live loop's messages and events.
struct TickRecord {
  bool view = false;           // an FPV frame is due at this tick (its pose was kept)
  double clearance = 0.0;      // m, surface to surface, ground truth
  int primitive = -1;          // the nearest world primitive (-1: none)
  bool contact_began = false;  // this tick began a contact episode
};

class FlightRecorder {
 public:
  // `scenario` must outlive the recorder. Throws std::invalid_argument on a bad config.
  FlightRecorder(const sim::Scenario& scenario, const RecorderConfig& config);

  // The vehicle at rest at time t before the first tick: a sample (zero velocity and desired
  // speed, not flying), no view and no contact test.
  void start(double t, const Eigen::Vector3d& position, double yaw);
  // One control tick: the vehicle's state after it, the newest throttle sample (none: desired
  // speed 0) and whether the runtime flies a plan.
  TickRecord tick(double t, const link::VehicleState& state,
                  const std::optional<link::ThrottleSample>& throttle, bool flying);
  // Whether the runtime's count of successful replans has grown since the last call (a new plan
  // to record).
  bool newPlan(int planned);
  // A successful replan at t for course element `target` (-1: none) and the trajectory flown
  // from it.
  void plan(double t, int target, const traj::Trajectory& trajectory);

  // The course as of the newest sample (eval::course over the samples). Once it is complete and
  // the goal reached (eval::finishTime), the flight is done at that time.
  const CourseResult& trackCourse();
  const CourseResult& course() const {
    return course_;
  }  // as of the last trackCourse() (empty before)
  int nextElement() const { return course_.complete() ? -1 : course_.resolved; }
  std::optional<double> finishTime() const { return finish_time_; }  // s from the first sample

  // The flight is done at t (the first call counts): it ends settle_s later.
  void done(double t);
  std::optional<double> doneAt() const { return done_at_; }
  // "finished", "time limit", or "" while the flight goes on at time t.
  std::string end(double t) const;

  const Trace& trace() const { return trace_; }
  const std::vector<TraceSample>& samples() const { return trace_.samples; }
  Trace takeTrace() { return std::move(trace_); }  // the recorder is spent after it
  const std::vector<ContactEpisode>& contacts() const { return contacts_; }
  int collisions() const { return static_cast<int>(contacts_.size()); }
  std::optional<double> minClearance() const { return min_clearance_; }  // m, over the ticks
  std::optional<double> clearance() const { return clearance_; }         // m, the newest tick's
  double distance() const { return distance_; }  // m flown, over the samples
  void reserve(std::size_t samples) { trace_.samples.reserve(samples); }

  // The ground-truth metrics of the trace recorded so far.
  TrialMetrics metrics() const;

 private:
  const sim::Scenario& scenario_;
  RecorderConfig config_;
  Trace trace_;
  double next_view_ = 0.0;
  int planned_seen_ = 0;
  CourseResult course_;
  std::optional<double> finish_time_, done_at_;
  std::vector<ContactEpisode> contacts_;
  bool in_contact_ = false;
  std::optional<double> min_clearance_, clearance_;
  double distance_ = 0.0;
};

}  // namespace gpa::eval
