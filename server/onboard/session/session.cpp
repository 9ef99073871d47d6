#include "server/onboard/session/session.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "server/onboard/record/metrics.hpp"
#include "server/onboard/record/sim_drone.hpp"
#include "server/onboard/session/flight.hpp"
#include "server/onboard/session/mapper.hpp"
#include "server/onboard/session/publishers.hpp"
#include "server/onboard/session/report.hpp"
#include "server/onboard/session/snapshot.hpp"
#include "server/onboard/session/video.hpp"

namespace gpa::session {

const char* topicName(Topic topic) {
  switch (topic) {
    case Topic::kVehicleState:
      return "/vehicle/state";
    case Topic::kTf:
      return "/tf";
    case Topic::kFpvImage:
      return "/fpv/image";
    case Topic::kFpvAnnotations:
      return "/fpv/annotations";
    case Topic::kScene:
      return "/scene";
    case Topic::kPlanStats:
      return "/plan/stats";
    case Topic::kSessionMetrics:
      return "/session/metrics";
    case Topic::kSessionEvents:
      return "/session/events";
    case Topic::kFlightController:
      return "/vehicle/flight_controller";
    case Topic::kInputGaze:
      return "/input/gaze";
    case Topic::kInputThrottle:
      return "/input/throttle";
    case Topic::kInputSticks:
      return "/input/sticks";
    case Topic::kInputDepth:
      return "/input/depth";
    case Topic::kInputDepthPose:
      return "/input/depth_pose";
    case Topic::kInputVehicle:
      return "/input/vehicle";
    case Topic::kOutputSetpoint:
      return "/output/setpoint";
  }
  return "?";
}

const char* toString(RunState state) {
  switch (state) {
    case RunState::kReady:
      return "ready";
    case RunState::kRunning:
      return "running";
    case RunState::kStopped:
      return "stopped";
    case RunState::kFinished:
      return "finished";
  }
  return "?";
}

SessionConfig::SessionConfig()
    : depth_camera(eval::defaultDepthCamera()),
      fpv_camera(eval::defaultFpvCamera()),
      depth_noise(eval::defaultDepthNoise()) {}

std::string validate(const SessionConfig& c) {
  if (std::string e = runtime::validate(c.runtime); !e.empty()) return "runtime." + e;
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.depth_rate)) return "depth_rate: must be positive";
  if (!positive(c.control_rate)) return "control_rate: must be positive";
  if (!positive(c.fpv_rate) || c.fpv_rate > c.control_rate)
    return "fpv_rate: must be positive and at most control_rate";
  if (!positive(c.state_rate) || c.state_rate > c.control_rate)
    return "state_rate: must be positive and at most control_rate";
  if (!positive(c.scene_rate)) return "scene_rate: must be positive";
  if (!positive(c.metrics_rate)) return "metrics_rate: must be positive";
  if (!positive(c.map_rate)) return "map_rate: must be positive";
  if (!positive(c.depth_unit_m) || c.depth_unit_m > 1.0) return "depth_unit_m: must be in (0, 1] m";
  if (c.jpeg_quality < 1 || c.jpeg_quality > 100) return "jpeg_quality: must be 1..100";
  if (c.render_threads < 1 || c.render_threads > 16) return "render_threads: must be 1..16";
  if (c.flight_controller && !c.realtime)
    return "realtime: a flight controller flies in real time (no --fast)";
  if (c.radio_throttle && !c.flight_controller) return "radio_throttle: needs a flight controller";
  return {};
}

std::string validate(const FlightOptions& o) {
  if (o.intent != sim::OperatorKind::kGaze && o.intent != sim::OperatorKind::kRc)
    return "intent: must be gaze or rc";
  if (o.time_limit_s && !(std::isfinite(*o.time_limit_s) && *o.time_limit_s > 0.0)) {
    return "time_limit_s: must be a positive number of seconds";
  }
  if (o.time_limit_s && *o.time_limit_s > 24.0 * 3600.0)
    return "time_limit_s: must be at most 86400 s (a day)";
  return {};
}

namespace {

using Clock = std::chrono::steady_clock;

}  // namespace

struct Session::Impl {
  explicit Impl(const SessionConfig& c, Sink s, Wanted w)
      : config(c),
        runtime_config(c.runtime),
        sink(std::move(s)),
        wanted(std::move(w)),
        mapper(c.depth_camera, c.max_scene_voxels),
        video(config, sink),
        publish(sink, wanted, video, mapper) {}

  SessionConfig config;
  runtime::RuntimeConfig runtime_config;  // for the next flight (under status_mutex)
  Sink sink;
  Wanted wanted;
  std::unique_ptr<Flight> flight;
  std::shared_ptr<const sim::Scenario> next_scenario;  // scenario of the next reset
  FlightOptions next_options;                          // for the next flight (under status_mutex)
  std::function<void(const FlightReport&)> on_flight_end;  // (under status_mutex)
  std::function<void(const FlightReport&)> on_flight_started, on_flight_closed;  // (the same)
  // Tells on_flight_closed of a flight that has run and is over (once).
  void closeFlight(Flight& f);
  std::atomic<double> clock{0.0};  // the flight's simulation time
  std::atomic<long> overruns{0};

  // Commands for the control thread.
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<std::function<void()>> commands;
  bool quit = false;
  mutable std::mutex status_mutex;
  SessionStatus status;

  // The mapper and video threads (made before the control thread, stopped after it).
  Mapper mapper;
  VideoThread video;
  Publishers publish;
  std::thread control;

  // A replan snapshot asked for (control thread, under `mutex`).
  struct SnapshotRequest {
    std::promise<Session::Snapshot> done;
  };
  std::shared_ptr<SnapshotRequest> snapshot_request;
  long snapshot_count = 0;
  void captureSnapshot(Flight& f, SnapshotRequest& request);

  void run();
  void tick(Flight& f);
  void recordPlan(Flight& f);
  void checkEnd(Flight& f);
  void finish(Flight& f, const std::string& end);
  void newFlight(std::shared_ptr<const sim::Scenario> scenario);
  void updateStatus();
  void watchCameras(const Flight& f);  // a "camera" event when a real camera's state changes
  // The flight controller's events as "vehicle" events; whether the runtime steers (else it is
  // suspended, saying why).
  void watchFlightController(Flight& f);
  std::string camera_states[2];  // depth's, fpv's: "state: reason" as last told
  void call(std::function<void()> command);
};

void Session::Impl::newFlight(std::shared_ptr<const sim::Scenario> scenario) {
  const int number = flight ? flight->flight + 1 : 0;
  FlightOptions options;
  {
    std::lock_guard lock(status_mutex);
    config.runtime = runtime_config;
    options = next_options;
  }
  if (flight && flight->state != RunState::kFinished) closeFlight(*flight);
  auto next =
      std::make_unique<Flight>(std::move(scenario), config, number, options, &sink, &wanted);
  {
    std::lock_guard lock(mutex);  // pushGaze and pushThrottle reach the flight under it
    std::swap(flight, next);
    clock = 0.0;
  }
  next.reset();
  updateStatus();
}

void Session::Impl::closeFlight(Flight& f) {
  if (f.started_at_ns == 0 || f.closed) return;
  f.closed = true;
  std::function<void(const FlightReport&)> callback;
  {
    std::lock_guard lock(status_mutex);
    callback = on_flight_closed;
  }
  if (callback) callback(makeReport(f));
}

void Session::Impl::watchCameras(const Flight& f) {
  const camera::CaptureStream* streams[2] = {config.depth_stream.get(), config.fpv_stream.get()};
  for (int i = 0; i < 2; ++i) {
    if (!streams[i]) continue;
    const camera::StreamStatus s = streams[i]->status();
    // A stall's reason counts up; the state alone tells when to speak.
    const std::string state = camera::toString(s.state);
    if (state == camera_states[i]) continue;
    camera_states[i] = state;
    publish.event(f, "camera",
                  s.role + " camera (" + s.source.substr(0, 120) + "): " + state +
                      (s.reason.empty() ? "" : ": " + s.reason));
  }
}

void Session::Impl::watchFlightController(Flight& f) {
  for (const mavlink::FlightControllerEvent& e : f.flight_controller->takeEvents())
    publish.event(f, "vehicle", e.message);
  f.steering = f.flight_controller->steering();
  if (f.steering) {
    f.suspended_for.clear();  // the next tick starts afresh from where the vehicle is
    return;
  }
  const mavlink::FlightControllerStatus s = f.flight_controller->status();
  std::string why;
  if (s.link_lost) {
    why = "LINK LOST: no telemetry from the flight controller";
  } else if (!s.armed) {
    why = "the flight controller is disarmed: the planner does not steer";
  } else {
    why = "the flight controller is in " + (s.mode.empty() ? std::string("no mode yet") : s.mode) +
          ", not " + (s.autopilot == mavlink::Autopilot::kArduPilot ? "GUIDED" : "OFFBOARD") +
          ": the planner does not steer";
  }
  if (why != f.suspended_for) {
    f.suspended_for = why;
    publish.event(f, "suspend", why);  // (a recording's re-run suspends its runtime here too)
    f.runtime->suspend(why);
  }
}

void Session::Impl::updateStatus() {
  const Flight& f = *flight;
  std::lock_guard lock(status_mutex);
  status.scenario = f.scenario->name;
  status.state = f.state;
  status.t = f.t;
  status.flight = f.flight;
  status.mode = f.runtime->mode();
  status.mode_reason = f.runtime->modeReason();
  status.passed = f.recorder.course().passed;
  status.resolved = f.recorder.course().resolved;
  status.total = f.recorder.course().total;
  status.collisions = f.recorder.collisions();
  status.replans = f.runtime->stats().replans;
  status.overruns = overruns;
  status.video_frames = video.frames();
  status.options = f.options;
  status.end = f.end;
}

// Runs `command` on the control thread and waits for it.
void Session::Impl::call(std::function<void()> command) {
  if (std::this_thread::get_id() == control.get_id()) return command();
  std::promise<void> done;
  {
    std::lock_guard lock(mutex);
    commands.push_back([&] {
      try {
        command();
        updateStatus();  // what the caller reads next
        done.set_value();
      } catch (...) {
        done.set_exception(std::current_exception());
      }
    });
  }
  wake.notify_all();
  done.get_future().get();
}

Session::Session(const SessionConfig& config, sim::Scenario scenario, Sink sink, Wanted wanted) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("session config: " + e);
  if (!sink) throw std::invalid_argument("session: no sink");
  impl_ = std::make_unique<Impl>(config, std::move(sink), std::move(wanted));
  impl_->next_scenario = std::make_shared<const sim::Scenario>(std::move(scenario));
  impl_->newFlight(impl_->next_scenario);
  impl_->control = std::thread([this] { impl_->run(); });
}

Session::~Session() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->quit = true;
  }
  impl_->wake.notify_all();
  impl_->control.join();
  impl_->closeFlight(*impl_->flight);
  // Then the video and mapper threads, with the Impl.
}

std::string Session::pushGaze(double u, double v, double confidence, double age_s) {
  if (!std::isfinite(u) || !std::isfinite(v)) return "u and v must be finite numbers";
  if (u < 0.0 || u > 1.0 || v < 0.0 || v > 1.0)
    return "u and v must lie in 0..1 (the FPV image, normalised)";
  if (!std::isfinite(confidence) || confidence < 0.0 || confidence > 1.0)
    return "confidence must lie in 0..1";
  if (!std::isfinite(age_s) || age_s < 0.0) return "age must be a finite number of seconds, >= 0";
  std::lock_guard lock(impl_->mutex);  // the flight may be replaced by a reset
  impl_->flight->inputs.pushGaze(u, v, confidence, impl_->clock - age_s);
  return {};
}

std::string Session::pushThrottle(double value) {
  if (!std::isfinite(value) || value < 0.0 || value > 1.0) return "value must lie in 0..1";
  std::lock_guard lock(impl_->mutex);
  impl_->flight->inputs.pushThrottle(value, impl_->clock);
  return {};
}

std::string Session::pushSticks(double roll, double pitch, double climb) {
  for (const auto& [name, v] :
       {std::pair<const char*, double>{"roll", roll}, {"pitch", pitch}, {"climb", climb}}) {
    if (!std::isfinite(v)) return std::string(name) + " must be a finite number";
    if (v < -1.0 || v > 1.0) return std::string(name) + " must lie in -1..1";
  }
  intent::RcSticks s;
  s.roll = roll;
  s.pitch = pitch;
  s.climb = climb;
  std::lock_guard lock(impl_->mutex);
  impl_->flight->inputs.pushSticks(s);
  return {};
}

void Session::start() {
  impl_->call([this] {
    Flight& f = *impl_->flight;
    if (f.state == RunState::kRunning) return;
    if (f.state == RunState::kFinished) {
      impl_->publish.event(
          f, "session",
          "flight " + std::to_string(f.flight) + " has " +
              (f.end == "finished" ? std::string("finished") : "reached its time limit") +
              ": reset for a new flight");
      return;
    }
    const bool first = f.started_at_ns == 0;
    if (first) f.started_at_ns = wallNowNs();
    f.state = RunState::kRunning;
    if (first) {
      std::function<void(const FlightReport&)> callback;
      {
        std::lock_guard lock(impl_->status_mutex);
        callback = impl_->on_flight_started;
      }
      if (callback) callback(makeReport(f));
    }
    impl_->publish.event(f, "session", "started: " + f.scenario->name);
  });
}

void Session::stop() {
  impl_->call([this] {
    Flight& f = *impl_->flight;
    if (f.state != RunState::kRunning) return;
    f.state = RunState::kStopped;
    impl_->publish.event(f, "session", "stopped at t = " + std::to_string(f.t) + " s");
  });
}

void Session::reset() {
  impl_->call([this] {
    impl_->newFlight(impl_->next_scenario);
    impl_->publish.event(*impl_->flight, "session",
                         "reset: " + impl_->flight->scenario->name + " from its start");
  });
}

void Session::reset(sim::Scenario scenario) {
  auto s = std::make_shared<const sim::Scenario>(std::move(scenario));
  impl_->call([this, s] {
    impl_->next_scenario = s;
    impl_->newFlight(s);
    impl_->publish.event(*impl_->flight, "session",
                         "scenario " + s->name + " selected, at its start");
  });
}

void Session::event(const std::string& kind, const std::string& message) {
  impl_->call([&] { impl_->publish.event(*impl_->flight, kind, message); });
}

runtime::RuntimeConfig Session::runtimeConfig() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->runtime_config;
}

std::string Session::setRuntimeConfig(const runtime::RuntimeConfig& config) {
  if (std::string e = runtime::validate(config); !e.empty()) return e;
  std::lock_guard lock(impl_->status_mutex);
  impl_->runtime_config = config;
  return {};
}

std::string Session::setFlightOptions(const FlightOptions& options) {
  if (std::string e = validate(options); !e.empty()) return e;
  std::lock_guard lock(impl_->status_mutex);
  impl_->next_options = options;
  return {};
}

FlightOptions Session::flightOptions() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->status.options;
}

FlightOptions Session::nextFlightOptions() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->next_options;
}

FlightReport Session::report() {
  FlightReport out;
  impl_->call([&] { out = makeReport(*impl_->flight); });
  return out;
}

void Session::onFlightEnd(std::function<void(const FlightReport&)> callback) {
  std::lock_guard lock(impl_->status_mutex);
  impl_->on_flight_end = std::move(callback);
}

void Session::onFlightStarted(std::function<void(const FlightReport&)> callback) {
  std::lock_guard lock(impl_->status_mutex);
  impl_->on_flight_started = std::move(callback);
}

void Session::onFlightClosed(std::function<void(const FlightReport&)> callback) {
  std::lock_guard lock(impl_->status_mutex);
  impl_->on_flight_closed = std::move(callback);
}

SessionStatus Session::status() const {
  std::lock_guard lock(impl_->status_mutex);
  return impl_->status;
}

const SessionConfig& Session::config() const { return impl_->config; }

Session::Snapshot Session::saveSnapshot(double timeout_s) {
  auto request = std::make_shared<Impl::SnapshotRequest>();
  std::future<Snapshot> result = request->done.get_future();
  {
    std::lock_guard lock(impl_->mutex);
    if (impl_->snapshot_request) throw std::runtime_error("a snapshot is being taken already");
    impl_->snapshot_request = request;
  }
  if (result.wait_for(std::chrono::duration<double>(timeout_s)) != std::future_status::ready) {
    std::lock_guard lock(impl_->mutex);
    if (impl_->snapshot_request == request) {
      impl_->snapshot_request.reset();
      throw std::runtime_error(
          "no replan within " + std::to_string(timeout_s) +
          " s: a snapshot captures a replan as it happens (the drone replans while it is flown)");
    }
  }
  return result.get();  // (taken just as the wait ran out, or failed with the reason)
}

void Session::Impl::captureSnapshot(Flight& f, SnapshotRequest& request) {
  try {
    Session::Snapshot out = saveReplanSnapshot(f, config.snapshot_dir, snapshot_count);
    publish.event(f, "snapshot",
                  "replan at t = " + std::to_string(out.t) + " s saved to " + out.problem.string());
    request.done.set_value(std::move(out));
  } catch (...) {
    request.done.set_exception(std::current_exception());
  }
}

// ---- The control thread
// ---------------------------------------------------------------------------

void Session::Impl::run() {
  const double dt = 1.0 / config.control_rate;
  Clock::time_point origin = Clock::now();  // wall time of the flight's t = 0 (real time)
  Clock::time_point next_idle = Clock::now();
  bool was_running = false;
  for (;;) {
    std::deque<std::function<void()>> todo;
    {
      std::unique_lock lock(mutex);
      if (quit) return;
      todo.swap(commands);
    }
    for (auto& command : todo) command();
    Flight& f = *flight;
    if (f.state != RunState::kRunning) {
      was_running = false;
      if (f.flight_controller) watchFlightController(f);
      if (Clock::now() >= next_idle) {  // the hovering drone, 2 frames a second, for the console
        publish.idle(f);
        if (f.flight_controller) publish.flightController(f);
        updateStatus();
        watchCameras(f);
        next_idle = Clock::now() + std::chrono::milliseconds(500);
      }
      std::unique_lock lock(mutex);
      wake.wait_until(lock, next_idle, [&] { return quit || !commands.empty(); });
      continue;
    }
    const double t = static_cast<double>(f.k + 1) * dt;
    if (config.realtime) {
      if (!was_running) {
        origin = Clock::now() -
                 std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(f.t));
        // Messages carry the wall time their moment was flown at: the clock (re)starts now.
        f.epoch_ns = wallNowNs() - static_cast<std::uint64_t>(std::llround(f.t * 1e9));
      }
      const auto due =
          origin + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(t));
      const auto now = Clock::now();
      if (now < due) {
        std::unique_lock lock(mutex);
        // A command first.
        if (wake.wait_until(lock, due, [&] { return quit || !commands.empty(); })) continue;
      } else if (now - due > std::chrono::duration<double>(dt)) {
        ++overruns;
        if (now - due > std::chrono::milliseconds(250)) {  // too far behind: let the lag go
          origin += now - due;
          f.epoch_ns += static_cast<std::uint64_t>(
              std::chrono::duration_cast<std::chrono::nanoseconds>(now - due).count());
        }
      }
    }
    was_running = true;
    tick(f);
  }
}

void Session::Impl::tick(Flight& f) {
  const double dt = 1.0 / config.control_rate;
  ++f.k;
  const double t = static_cast<double>(f.k) * dt;
  const int replans_before = f.runtime->stats().replans + f.runtime->stats().failures;
  if (f.flight_controller) {
    watchFlightController(f);
    f.tapped_vehicle->state();  // recorded at the control rate (the runtime reads it seldom)
    if (f.steering) f.runtime->tick(t);
  } else {
    f.sim_vehicle.advanceTo(t);
    f.tapped_vehicle->state();
    f.runtime->tick(t);
  }
  // A replan ran: its grid is the planner's now.
  if (f.runtime->stats().replans + f.runtime->stats().failures != replans_before) {
    std::shared_ptr<SnapshotRequest> request;
    {
      std::lock_guard lock(mutex);
      request = std::exchange(snapshot_request, nullptr);
    }
    if (request) captureSnapshot(f, *request);
  }
  f.t = t;
  clock = t;
  const link::VehicleState s = f.vehicle.state();
  const auto& throttle = f.runtime->throttleSample();
  if (throttle) f.last_throttle = throttle->value;
  const eval::TickRecord record =
      f.recorder.tick(t, s, throttle, f.runtime->mode() == runtime::Mode::kFlying);
  if (f.k % 10 == 0) f.flown.push_back(s.position);
  if (record.contact_began) {  // ground truth: one event per contact episode
    const std::string what =
        record.primitive >= 0 ? f.scenario->world.primitive(record.primitive).id : "the world";
    publish.event(f, "collision", "contact with " + what);
  }

  if (f.runtime->mode() != f.last_mode || f.runtime->modeReason() != f.last_mode_reason) {
    f.last_mode = f.runtime->mode();
    f.last_mode_reason = f.runtime->modeReason();
    if (f.last_mode != runtime::Mode::kFlying) {
      publish.event(f, "mode",
                    std::string(runtime::toString(f.last_mode)) + ": " + f.last_mode_reason);
    } else {
      publish.event(f, "mode", "flying");
    }
  }
  publish.replans(f);
  recordPlan(f);
  if (f.runtime->stats().depth_frames != f.depth_frames_seen) {  // a new depth frame was fused
    f.depth_frames_seen = f.runtime->stats().depth_frames;
    if (t + 1e-9 >= f.next_map && f.runtime->depthFrame()) {
      f.next_map = t + 1.0 / config.map_rate;
      mapper.submit(f.flight, *f.runtime->depthFrame());
    }
  }

  auto every = [&](double rate) {
    const long n = std::max(1L, std::lround(config.control_rate / rate));
    return f.k % n == 0;
  };
  if (every(config.state_rate)) publish.state(f);
  // FPV frames at fpv_rate exactly (30 Hz is no whole number of ticks); the recorder keeps their
  // poses for the metrics (first seen), whether or not anybody watches.
  if (f.fpv) {  // a real camera's frames as they come
    if (std::optional<link::FpvFrame> real = f.fpv->poll(t)) publish.frame(f, std::move(real));
  } else if (record.view) {
    publish.frame(f);
  }
  if (every(config.scene_rate)) publish.scene(f);
  if (f.flight_controller && every(2.0)) publish.flightController(f);
  if (every(10.0)) publish.course(f);  // the flight is done once the course is and the goal reached
  if (every(config.metrics_rate)) publish.metrics(f, overruns);
  if (every(10.0)) {
    updateStatus();
    watchCameras(f);
  }
  checkEnd(f);
}

// Every successful replan's trajectory, with the course element it was made for (the next one
// not yet resolved; -1 once the course is done), for the topological stability.
void Session::Impl::recordPlan(Flight& f) {
  if (!f.recorder.newPlan(f.runtime->stats().planned)) return;
  publish.course(f);  // the course as of this tick
  f.recorder.plan(f.t, f.recorder.nextElement(), f.runtime->trajectory());
}

// The flight ends by itself (eval::FlightRecorder::end): 0.5 s after the course is done and the
// goal reached, as a trial settles, or when its time limit passes.
void Session::Impl::checkEnd(Flight& f) {
  if (const std::string end = f.recorder.end(f.t); !end.empty()) finish(f, end);
}

void Session::Impl::finish(Flight& f, const std::string& end) {
  f.state = RunState::kFinished;
  f.end = end;
  publish.course(f);
  char buf[160];
  if (end == "finished") {
    std::snprintf(buf, sizeof buf, "finished in %.1f s, %d/%d passed",
                  f.recorder.finishTime().value_or(f.t), f.recorder.course().passed,
                  f.recorder.course().total);
  } else {
    std::snprintf(buf, sizeof buf, "time limit %g s reached, %d/%d passed", *f.options.time_limit_s,
                  f.recorder.course().passed, f.recorder.course().total);
  }
  publish.event(f, "flight", buf);
  publish.state(f);
  publish.metrics(f, overruns);
  updateStatus();
  std::function<void(const FlightReport&)> callback;
  {
    std::lock_guard lock(status_mutex);
    callback = on_flight_end;
  }
  if (callback) callback(makeReport(f));
  closeFlight(f);
}

}  // namespace gpa::session
