#include "server/session/session.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <fstream>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "hardware/sim/sim_sensors.hpp"
#include "hardware/sim/sim_vehicle.hpp"
#include "planner/map/depth_points.hpp"
#include "planner/map/global/global_map.hpp"
#include "server/eval/metrics.hpp"
#include "server/eval/trial.hpp"
#include "server/mapio/map_files.hpp"
#include "server/plan/plan_io.hpp"
#include "server/session/jpeg.hpp"
#include "server/session/messages.hpp"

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
  if (c.jpeg_quality < 1 || c.jpeg_quality > 100) return "jpeg_quality: must be 1..100";
  if (c.render_threads < 1 || c.render_threads > 16) return "render_threads: must be 1..16";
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

std::uint64_t wallNowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

// The pilot's gaze and throttle as the runtime polls them: samples pushed from the network
// (any thread) wait in a bounded buffer, stamped with the flight's simulation clock.
class PilotInputs final : public link::GazeSource {
 public:
  explicit PilotInputs(const geometry::CameraModel& fpv)
      : width_(fpv.intrinsics.width), height_(fpv.intrinsics.height) {}

  void pushGaze(double u, double v, double confidence, double now) {
    intent::GazeSample s;
    s.t = now;
    s.pixel = Eigen::Vector2d(u * width_ - 0.5, v * height_ - 0.5);  // normalised -> pixel centres
    s.confidence = confidence;
    std::lock_guard lock(mutex_);
    if (gaze_.size() >= 512)
      gaze_.pop_front();  // bounded: about 4 s of a 120 Hz tracker between polls
    gaze_.push_back(s);
    last_gaze_ = s;
  }
  void pushThrottle(double value, double now) {
    std::lock_guard lock(mutex_);
    throttle_ = link::ThrottleSample{now, value};
  }
  std::vector<intent::GazeSample> poll(double /*now*/) override {
    std::lock_guard lock(mutex_);
    std::vector<intent::GazeSample> out(gaze_.begin(), gaze_.end());
    gaze_.clear();
    return out;
  }
  void pushSticks(const intent::RcSticks& sticks) {
    std::lock_guard lock(mutex_);
    sticks_ = sticks;
  }
  std::optional<intent::RcSticks>
  pollSticks() {  // the newest, once (the runtime stamps it on poll)
    std::lock_guard lock(mutex_);
    return std::exchange(sticks_, std::nullopt);
  }
  std::optional<link::ThrottleSample> pollThrottle() {
    std::lock_guard lock(mutex_);
    return std::exchange(throttle_, std::nullopt);
  }
  std::optional<intent::GazeSample> lastGaze() const {
    std::lock_guard lock(mutex_);
    return last_gaze_;
  }

 private:
  int width_, height_;
  mutable std::mutex mutex_;
  std::deque<intent::GazeSample> gaze_;
  std::optional<link::ThrottleSample> throttle_;
  std::optional<intent::RcSticks> sticks_;
  std::optional<intent::GazeSample> last_gaze_;
};

// The throttle half of the pilot's inputs (link::ThrottleSource and GazeSource both poll()).
class PilotThrottle final : public link::ThrottleSource {
 public:
  explicit PilotThrottle(PilotInputs& inputs) : inputs_(inputs) {}
  std::optional<link::ThrottleSample> poll(double) override { return inputs_.pollThrottle(); }

 private:
  PilotInputs& inputs_;
};

// The sticks half (an rc flight's intent: link::SticksSource).
class PilotSticks final : public link::SticksSource {
 public:
  explicit PilotSticks(PilotInputs& inputs) : inputs_(inputs) {}
  std::optional<intent::RcSticks> poll(double) override { return inputs_.pollSticks(); }

 private:
  PilotInputs& inputs_;
};

// The depth camera in whole millimetres (a D435's z16 stream): what a 16-bit PNG keeps exactly.
class MillimetreDepthCamera final : public link::DepthCamera {
 public:
  explicit MillimetreDepthCamera(std::unique_ptr<sim::SimDepthCamera> camera)
      : camera_(std::move(camera)) {}
  const geometry::CameraModel& model() const override { return camera_->model(); }
  std::optional<link::DepthFrame> poll(double now) override {
    std::optional<link::DepthFrame> f = camera_->poll(now);
    if (f) {
      for (float& z : f->image.depth) {
        const double mm =
            std::isfinite(z) && z > 0.0f ? std::round(static_cast<double>(z) * 1000.0) : 0.0;
        z = mm > 65535.0 ? 0.0f : static_cast<float>(mm) * 0.001f;  // as readDepthPng reads it back
      }
    }
    return f;
  }

 private:
  std::unique_ptr<sim::SimDepthCamera> camera_;
};

// What the video thread needs for one FPV frame.
struct FrameRequest {
  std::shared_ptr<const sim::Scenario> scenario;
  double t = 0.0;
  std::uint64_t ns = 0;
  geometry::Pose pose;
  std::optional<intent::GazeSample> raw_gaze;
  intent::FilteredGaze fixation;
  int fixation_window = 0;  // the gaze filter's window (samples)
  std::vector<Eigen::Vector3d> waypoints;
  std::optional<Eigen::Vector3d> local_target;
  std::vector<Eigen::Vector3d> trajectory;  // from now on
};

// One flight: a scenario flown from its start.
struct Flight {
  Flight(std::shared_ptr<const sim::Scenario> s, const SessionConfig& config, int number,
         const FlightOptions& flight_options)
      : scenario(std::move(s)),
        inputs(config.fpv_camera),
        throttle(inputs),
        sticks(inputs),
        flight(number),
        epoch_ns(wallNowNs()),
        options(flight_options) {
    if (!options.time_limit_s) options.time_limit_s = scenario->task.time_limit_s;
    vehicle.reset(scenario->start.position, scenario->start.yaw, 0.0);
    sim::SimCameraConfig camera;
    camera.rate = config.depth_rate;
    camera.render.threads = 1;
    depth = std::make_unique<MillimetreDepthCamera>(std::make_unique<sim::SimDepthCamera>(
        scenario->world, vehicle, config.depth_camera, config.depth_noise,
        (static_cast<std::uint64_t>(config.seed) << 32) ^ 0x9e3779b97f4a7c15ull, camera));
    runtime::RuntimeConfig runtime_config = eval::scenarioRuntimeConfig(*scenario, config.runtime);
    if (!options.perception_aware)
      runtime_config.planner.optimizer.weights.visibility = 0.0;  // as eval::runTrial
    const bool gaze = options.intent == sim::OperatorKind::kGaze;
    runtime = std::make_unique<runtime::Runtime>(runtime_config, vehicle, *depth, config.fpv_camera,
                                                 throttle, gaze ? &inputs : nullptr,
                                                 gaze ? nullptr : &sticks);
    last_mode_reason = runtime->modeReason();
    eval::TraceSample first;  // the start, at rest (as a trial's trace begins at t = 0)
    first.position = vehicle.state().position;
    first.yaw = scenario->start.yaw;
    samples.push_back(first);
  }
  std::uint64_t ns(double t) const {
    return epoch_ns + static_cast<std::uint64_t>(std::llround(t * 1e9));
  }

  std::shared_ptr<const sim::Scenario> scenario;
  sim::SimVehicle vehicle;
  std::unique_ptr<MillimetreDepthCamera> depth;
  PilotInputs inputs;
  PilotThrottle throttle;
  PilotSticks sticks;
  std::unique_ptr<runtime::Runtime> runtime;
  int flight = 0;
  std::uint64_t epoch_ns = 0;
  FlightOptions options;            // time_limit_s filled in
  std::uint64_t started_at_ns = 0;  // wall clock of the first start
  std::string end;                  // "finished" or "time limit" once it ended by itself
  std::optional<double>
      finish_time;          // s (eval::finishTime), once the course is done and the goal reached
  long k = 0;               // ticks run
  double next_frame = 0.0;  // time of the next FPV frame
  double t = 0.0;           // the last tick's time
  RunState state = RunState::kReady;
  // Bookkeeping for the channels and events, and the trace of the metrics (samples, plans, views).
  std::vector<eval::TraceSample> samples;
  std::vector<eval::PlannedPath> plans;  // every successful replan's trajectory
  std::vector<eval::FpvView> views;      // the body pose at every FPV frame
  int planned_seen = 0;
  std::vector<Eigen::Vector3d> flown;  // every 0.1 s
  std::size_t replans_seen = 0;
  int depth_frames_seen = 0;
  double next_map = 0.0;  // time the global map takes its next frame
  runtime::Mode last_mode = runtime::Mode::kHover;
  std::string last_mode_reason;
  int resolved_seen = 0;
  eval::CourseResult course;
  bool in_contact = false;
  int collisions = 0;
  std::optional<double> min_clearance;
  double distance = 0.0;
  double last_throttle = 0.0;
  std::optional<double> clearance;  // m, the newest tick's (ground truth)
};

}  // namespace

struct Session::Impl {
  SessionConfig config;
  Sink sink;
  Wanted wanted;
  bool wants(Topic t) const { return !wanted || wanted(t); }
  std::unique_ptr<Flight> flight;
  std::shared_ptr<const sim::Scenario> next_scenario;  // scenario of the next reset
  runtime::RuntimeConfig runtime_config;               // for the next flight
  FlightOptions next_options;                          // for the next flight (under status_mutex)
  std::function<void(const FlightReport&)> on_flight_end;  // (under status_mutex)
  std::atomic<double> clock{0.0};                          // the flight's simulation time
  std::atomic<long> overruns{0}, video_frames{0};

  // Commands for the control thread.
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<std::function<void()>> commands;
  bool quit = false;
  mutable std::mutex status_mutex;
  SessionStatus status;

  // The video thread.
  std::mutex video_mutex;
  std::condition_variable video_wake;
  std::optional<FrameRequest> frame_request;
  bool video_quit = false;

  std::thread control, video, mapper;

  // The mapper thread and what it shares (under map_mutex).
  struct MapRequest {
    int flight = 0;
    link::DepthFrame frame;
  };
  std::mutex map_mutex;
  std::condition_variable map_wake;
  std::optional<MapRequest> map_request;  // newest wins
  bool map_quit = false;
  int map_flight = -1;  // the flight the display voxels belong to
  std::vector<SceneVoxel> map_display;
  void mapLoop();

  // A replan snapshot asked for (control thread, under `mutex`).
  struct SnapshotRequest {
    std::promise<Session::Snapshot> done;
  };
  std::shared_ptr<SnapshotRequest> snapshot_request;
  long snapshot_count = 0;
  void captureSnapshot(Flight& f, SnapshotRequest& request);

  void run();
  void videoLoop();
  void tick(Flight& f);
  void publishIdle(Flight& f);
  void publishState(Flight& f);
  void requestFrame(Flight& f);
  void publishScene(Flight& f);
  void publishMetrics(Flight& f);
  void publishReplans(Flight& f);
  void trackCourse(Flight& f);
  void recordTrace(Flight& f);
  void checkEnd(Flight& f);
  void finish(Flight& f, const std::string& end);
  FlightReport makeReport(const Flight& f) const;
  void emit(Flight& f, const std::string& kind, const std::string& message) {
    sink(Topic::kSessionEvents, f.ns(f.t), sessionEventJson(f.t, kind, message));
  }
  void newFlight(std::shared_ptr<const sim::Scenario> scenario) {
    const int number = flight ? flight->flight + 1 : 0;
    FlightOptions options;
    {
      std::lock_guard lock(status_mutex);
      config.runtime = runtime_config;
      options = next_options;
    }
    auto next = std::make_unique<Flight>(std::move(scenario), config, number, options);
    {
      std::lock_guard lock(mutex);  // pushGaze and pushThrottle reach the flight under it
      std::swap(flight, next);
      clock = 0.0;
    }
    next.reset();
    updateStatus();
  }
  void updateStatus() {
    const Flight& f = *flight;
    std::lock_guard lock(status_mutex);
    status.scenario = f.scenario->name;
    status.state = f.state;
    status.t = f.t;
    status.flight = f.flight;
    status.mode = f.runtime->mode();
    status.mode_reason = f.runtime->modeReason();
    status.passed = f.course.passed;
    status.resolved = f.course.resolved;
    status.total = f.course.total;
    status.collisions = f.collisions;
    status.replans = f.runtime->stats().replans;
    status.overruns = overruns;
    status.video_frames = video_frames;
    status.options = f.options;
    status.end = f.end;
  }
  // Runs `command` on the control thread and waits for it.
  void call(std::function<void()> command) {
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
};

Session::Session(const SessionConfig& config, sim::Scenario scenario, Sink sink, Wanted wanted)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("session config: " + e);
  if (!sink) throw std::invalid_argument("session: no sink");
  impl_->config = config;
  impl_->runtime_config = config.runtime;
  impl_->sink = std::move(sink);
  impl_->wanted = std::move(wanted);
  impl_->next_scenario = std::make_shared<const sim::Scenario>(std::move(scenario));
  impl_->newFlight(impl_->next_scenario);
  impl_->control = std::thread([this] { impl_->run(); });
  impl_->video = std::thread([this] { impl_->videoLoop(); });
  impl_->mapper = std::thread([this] { impl_->mapLoop(); });
}

Session::~Session() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->quit = true;
  }
  impl_->wake.notify_all();
  impl_->control.join();
  {
    std::lock_guard lock(impl_->video_mutex);
    impl_->video_quit = true;
  }
  impl_->video_wake.notify_all();
  impl_->video.join();
  {
    std::lock_guard lock(impl_->map_mutex);
    impl_->map_quit = true;
  }
  impl_->map_wake.notify_all();
  impl_->mapper.join();
}

std::string Session::pushGaze(double u, double v, double confidence) {
  if (!std::isfinite(u) || !std::isfinite(v)) return "u and v must be finite numbers";
  if (u < 0.0 || u > 1.0 || v < 0.0 || v > 1.0)
    return "u and v must lie in 0..1 (the FPV image, normalised)";
  if (!std::isfinite(confidence) || confidence < 0.0 || confidence > 1.0)
    return "confidence must lie in 0..1";
  std::lock_guard lock(impl_->mutex);  // the flight may be replaced by a reset
  impl_->flight->inputs.pushGaze(u, v, confidence, impl_->clock);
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
      impl_->emit(f, "session",
                  "flight " + std::to_string(f.flight) + " has " +
                      (f.end == "finished" ? std::string("finished") : "reached its time limit") +
                      ": reset for a new flight");
      return;
    }
    if (f.started_at_ns == 0) f.started_at_ns = wallNowNs();
    f.state = RunState::kRunning;
    impl_->emit(f, "session", "started: " + f.scenario->name);
  });
}

void Session::stop() {
  impl_->call([this] {
    Flight& f = *impl_->flight;
    if (f.state != RunState::kRunning) return;
    f.state = RunState::kStopped;
    impl_->emit(f, "session", "stopped at t = " + std::to_string(f.t) + " s");
  });
}

void Session::reset() {
  impl_->call([this] {
    impl_->newFlight(impl_->next_scenario);
    impl_->emit(*impl_->flight, "session",
                "reset: " + impl_->flight->scenario->name + " from its start");
  });
}

void Session::reset(sim::Scenario scenario) {
  auto s = std::make_shared<const sim::Scenario>(std::move(scenario));
  impl_->call([this, s] {
    impl_->next_scenario = s;
    impl_->newFlight(s);
    impl_->emit(*impl_->flight, "session", "scenario " + s->name + " selected, at its start");
  });
}

void Session::event(const std::string& kind, const std::string& message) {
  impl_->call([&] { impl_->emit(*impl_->flight, kind, message); });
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
  impl_->call([&] { out = impl_->makeReport(*impl_->flight); });
  return out;
}

void Session::onFlightEnd(std::function<void(const FlightReport&)> callback) {
  std::lock_guard lock(impl_->status_mutex);
  impl_->on_flight_end = std::move(callback);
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
    const auto& inputs = f.runtime->lastReplanInputs();
    if (!inputs) throw std::runtime_error("no replan inputs");
    const planner::Planner& planner = f.runtime->planner();
    server::ReplanSnapshot s;
    s.config =
        f.runtime->config().planner;  // as given: the planner prepares it again (radius allowance)
    s.depth_camera = planner.depthCamera();
    s.fpv_camera = planner.fpvCamera();
    s.request = inputs->request;
    s.request.depth = &inputs->depth.image;
    s.time = inputs->t;
    s.window_center = planner.windowCenter(inputs->depth.pose);
    s.occupied = planner.grid().voxels(map::VoxelState::kOccupied);
    s.free = planner.grid().voxels(map::VoxelState::kFree);
    std::filesystem::path dir = config.snapshot_dir.empty()
                                    ? std::filesystem::temp_directory_path() / "gpa-snapshots"
                                    : config.snapshot_dir;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
      throw std::runtime_error("cannot create the snapshot folder " + dir.string() + ": " +
                               ec.message());
    char stem[96];
    std::snprintf(stem, sizeof stem, "replan-%llu-f%d-%.2f-%ld",
                  static_cast<unsigned long long>(f.epoch_ns / 1000000ull), f.flight, inputs->t,
                  ++snapshot_count);
    Session::Snapshot out;
    out.problem = dir / (std::string(stem) + ".json");
    out.depth = dir / (std::string(stem) + "-depth.png");
    try {
      server::writeDepthPng(out.depth.string(), inputs->depth.image);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("cannot write the depth PNG: ") + e.what());
    }
    std::ofstream file(out.problem);
    file << server::replanSnapshotJson(s, out.depth.filename().string()) << "\n";
    if (!file) throw std::runtime_error("cannot write " + out.problem.string());
    out.t = inputs->t;
    const auto& plan = f.runtime->lastPlan();
    out.status = plan ? planner::toString(plan->status) : "none";
    if (plan && plan->optimized) {
      out.pieces = server::trajectoryPiecesJson(plan->result.trajectory);
      out.local_target = plan->intent.target.point;
      out.path = plan->intent.path.path;
      out.iterations = plan->result.iterations;
      out.searched_legs = plan->searched_legs;
    }
    emit(f, "snapshot",
         "replan at t = " + std::to_string(inputs->t) + " s saved to " + out.problem.string());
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
      if (Clock::now() >= next_idle) {  // the hovering drone, 2 frames a second, for the console
        publishIdle(f);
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
        if (wake.wait_until(lock, due, [&] { return quit || !commands.empty(); }))
          continue;  // a command first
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
  const Eigen::Vector3d before = f.vehicle.state().position;
  f.vehicle.advanceTo(t);
  const int replans_before = f.runtime->stats().replans + f.runtime->stats().failures;
  f.runtime->tick(t);
  if (f.runtime->stats().replans + f.runtime->stats().failures !=
      replans_before) {  // a replan ran: its grid is the planner's now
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
  f.distance += (s.position - before).norm();

  eval::TraceSample sample;
  sample.t = t;
  sample.position = s.position;
  sample.velocity = s.velocity;
  const intent::ThrottleConfig& throttle = f.runtime->planner().config().intent.throttle;
  if (const auto& th = f.runtime->throttleSample()) {
    f.last_throttle = th->value;
    sample.desired_speed = intent::desiredSpeed(std::clamp(th->value, 0.0, 1.0), throttle);
  }
  sample.flying = f.runtime->mode() == runtime::Mode::kFlying;
  const Eigen::Vector3d forward = s.attitude * Eigen::Vector3d::UnitX();
  sample.yaw = std::atan2(forward.y(), forward.x());
  f.samples.push_back(sample);
  if (f.k % 10 == 0) f.flown.push_back(s.position);

  // Contact with the world (ground truth), one episode per run of contact ticks.
  const double radius =
      f.runtime->config()
          .planner.optimizer.drone_radius;  // the true one (not with the map allowance)
  const sim::WorldDistance d = f.scenario->world.signedDistance(s.position);
  const double clearance = d.distance - radius;
  if (!f.min_clearance || clearance < *f.min_clearance) f.min_clearance = clearance;
  f.clearance = clearance;
  const bool contact = clearance < 0.0;
  if (contact && !f.in_contact) {
    ++f.collisions;
    const std::string what =
        d.primitive >= 0 ? f.scenario->world.primitive(d.primitive).id : "the world";
    emit(f, "collision", "contact with " + what);
  }
  f.in_contact = contact;

  if (f.runtime->mode() != f.last_mode || f.runtime->modeReason() != f.last_mode_reason) {
    f.last_mode = f.runtime->mode();
    f.last_mode_reason = f.runtime->modeReason();
    if (f.last_mode != runtime::Mode::kFlying) {
      emit(f, "mode", std::string(runtime::toString(f.last_mode)) + ": " + f.last_mode_reason);
    } else {
      emit(f, "mode", "flying");
    }
  }
  publishReplans(f);
  recordTrace(f);
  if (f.runtime->stats().depth_frames != f.depth_frames_seen) {  // a new depth frame was fused
    f.depth_frames_seen = f.runtime->stats().depth_frames;
    if (t + 1e-9 >= f.next_map && f.runtime->depthFrame()) {
      f.next_map = t + 1.0 / config.map_rate;
      {
        std::lock_guard lock(map_mutex);
        map_request = MapRequest{f.flight, *f.runtime->depthFrame()};
      }
      map_wake.notify_one();
    }
  }

  auto every = [&](double rate) {
    const long n = std::max(1L, std::lround(config.control_rate / rate));
    return f.k % n == 0;
  };
  if (every(config.state_rate)) publishState(f);
  if (t + 1e-9 >=
      f.next_frame) {  // FPV frames at fpv_rate exactly (30 Hz is no whole number of ticks)
    f.next_frame += 1.0 / config.fpv_rate;
    eval::FpvView view;  // for the metrics (first seen), whether or not anybody watches
    view.t = t;
    view.pose.position = s.position;
    view.pose.orientation = s.attitude;
    f.views.push_back(view);
    requestFrame(f);
  }
  if (every(config.scene_rate)) publishScene(f);
  if (every(10.0)) {
    trackCourse(f);
    if (!f.finish_time && f.course.complete())
      f.finish_time = eval::finishTime(f.course, f.scenario->task.goal, f.samples);
  }
  if (every(config.metrics_rate)) publishMetrics(f);
  if (every(10.0)) updateStatus();
  checkEnd(f);
}

// Every successful replan's trajectory, with the course element it was made for (the next one
// not yet resolved; -1 once the course is done), for the topological stability.
void Session::Impl::recordTrace(Flight& f) {
  const int planned = f.runtime->stats().planned;
  if (planned <= f.planned_seen) return;
  f.planned_seen = planned;
  trackCourse(f);  // the course as of this tick
  eval::PlannedPath path;
  path.t = f.t;
  path.target = f.course.complete() ? -1 : f.course.resolved;
  const traj::Trajectory& traj = f.runtime->trajectory();
  const double duration = traj.duration();
  const int n = std::max(1, static_cast<int>(std::ceil(duration / 0.05)));
  for (int i = 0; i <= n && traj.pieceCount() > 0; ++i)
    path.points.push_back(traj.position(duration * i / n));
  f.plans.push_back(std::move(path));
}

// The flight ends by itself: 0.5 s after the course is done and the goal reached (as a trial
// settles), or when its time limit passes.
void Session::Impl::checkEnd(Flight& f) {
  constexpr double kSettle = 0.5;
  if (f.finish_time && f.t + 1e-9 >= f.samples.front().t + *f.finish_time + kSettle)
    return finish(f, "finished");
  if (f.t + 1e-9 >= *f.options.time_limit_s) finish(f, "time limit");
}

void Session::Impl::finish(Flight& f, const std::string& end) {
  f.state = RunState::kFinished;
  f.end = end;
  trackCourse(f);
  char buf[160];
  if (end == "finished") {
    std::snprintf(buf, sizeof buf, "finished in %.1f s, %d/%d passed", f.finish_time.value_or(f.t),
                  f.course.passed, f.course.total);
  } else {
    std::snprintf(buf, sizeof buf, "time limit %g s reached, %d/%d passed", *f.options.time_limit_s,
                  f.course.passed, f.course.total);
  }
  emit(f, "flight", buf);
  publishState(f);
  publishMetrics(f);
  updateStatus();
  std::function<void(const FlightReport&)> callback;
  {
    std::lock_guard lock(status_mutex);
    callback = on_flight_end;
  }
  if (callback) callback(makeReport(f));
}

FlightReport Session::Impl::makeReport(const Flight& f) const {
  FlightReport r;
  r.scenario = f.scenario->name;
  r.flight = f.flight;
  r.options = f.options;
  r.end = f.state == RunState::kFinished ? f.end : toString(f.state);
  r.sim_time_s = f.t;
  r.started_at_ns = f.started_at_ns;
  r.desired_speed = f.scenario->task.desired_speed;
  eval::Trace trace;
  trace.samples = f.samples;
  trace.plans = f.plans;
  trace.views = f.views;
  eval::MetricsConfig metrics;
  metrics.drone_radius =
      f.runtime->config().planner.optimizer.drone_radius;  // the true one, as in a trial
  r.metrics = eval::computeMetrics(*f.scenario, trace, config.fpv_camera, metrics);
  const runtime::RuntimeStats& stats = f.runtime->stats();
  r.replans = stats.replans;
  r.failures = stats.failures;
  r.brakes = stats.brakes;
  return r;
}

void Session::Impl::publishIdle(Flight& f) {
  publishState(f);
  requestFrame(f);
  publishScene(f);
  updateStatus();
}

void Session::Impl::publishState(Flight& f) {
  const link::VehicleState s = f.vehicle.state();
  VehicleStateMessage m;
  m.t = f.t;
  m.p = s.position;
  m.v = s.velocity;
  m.q = s.attitude;
  m.throttle = f.last_throttle;
  m.desired_speed = f.samples.empty() ? 0.0 : f.samples.back().desired_speed;
  m.mode = runtime::toString(f.runtime->mode());
  m.mode_reason = f.runtime->modeReason();
  m.run_state = toString(f.state);
  m.scenario = f.scenario->name;
  m.flight = f.flight;
  m.intent = sim::toString(f.options.intent);
  m.perception_aware = f.options.perception_aware;
  m.clearance = f.clearance;
  const std::uint64_t ns = f.ns(f.t);
  sink(Topic::kVehicleState, ns, vehicleStateJson(m));
  sink(Topic::kTf, ns, frameTransformJson(ns, "world", "body", s.position, s.attitude));
}

void Session::Impl::requestFrame(Flight& f) {
  if (!wants(Topic::kFpvImage) && !wants(Topic::kFpvAnnotations)) return;
  const link::VehicleState s = f.vehicle.state();
  FrameRequest r;
  r.scenario = f.scenario;
  r.t = f.t;
  r.ns = f.ns(f.t);
  r.pose.position = s.position;
  r.pose.orientation = s.attitude;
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
  {
    std::lock_guard lock(video_mutex);
    frame_request = std::move(r);  // newest wins: a frame not yet begun is replaced
  }
  video_wake.notify_one();
}

void Session::Impl::publishReplans(Flight& f) {
  const auto& history = f.runtime->stats().history;
  for (; f.replans_seen < history.size(); ++f.replans_seen) {
    const runtime::ReplanRecord& r = history[f.replans_seen];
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
    m.desired_speed = r.desired_speed;
    m.target_range = r.target_range;
    m.target_moved = r.target_moved;
    m.head_clearance = r.head_clearance;
    m.min_clearance = r.min_clearance;
    const auto& plan = f.runtime->lastPlan();
    if (f.replans_seen + 1 == history.size() && plan &&
        plan->optimized) {  // the newest: its cost terms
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
    sink(Topic::kPlanStats, f.ns(r.t), planStatsJson(m));
  }
}

void Session::Impl::trackCourse(Flight& f) {
  f.course = eval::course(f.scenario->world, f.scenario->course, f.samples);
  // A resolved element changes what the pilot flies through next: the scene says so at once,
  // not at its next 2 Hz update (half a second of looking at a ring already behind the drone).
  if (f.resolved_seen < f.course.resolved) publishScene(f);
  for (; f.resolved_seen < f.course.resolved; ++f.resolved_seen) {
    const eval::ElementResult& e = f.course.elements[static_cast<std::size_t>(f.resolved_seen)];
    const std::string id = f.scenario->world.primitive(e.primitive).id;
    char buf[160];
    if (e.success) {
      std::snprintf(buf, sizeof buf, "passed %s (%d of %d), %.2f m inside the edge", id.c_str(),
                    f.resolved_seen + 1, f.course.total, e.clearance);
    } else {
      std::snprintf(buf, sizeof buf, "missed %s (%d of %d), %.2f m outside the edge", id.c_str(),
                    f.resolved_seen + 1, f.course.total, -e.clearance);
    }
    emit(f, "course", buf);
  }
}

void Session::Impl::publishScene(Flight& f) {
  if (!wants(Topic::kScene)) return;
  SceneContent scene;
  scene.world = &f.scenario->world;
  scene.course = f.scenario->course;
  scene.next_element = f.course.resolved;
  if (f.course.resolved <
      static_cast<int>(f.scenario->course.size())) {  // (f.course is filled in at 10 Hz)
    const int i = f.scenario->course[static_cast<std::size_t>(f.course.resolved)];
    const sim::Aabb b = f.scenario->world.primitiveBounds(i);
    scene.next_id = f.scenario->world.primitive(i).id;
    scene.next_center =
        0.5 * (b.min + b.max);  // the opening's centre: rings and gates are symmetric about it
  } else if (f.scenario->task.goal) {
    scene.next_id = "goal";
    scene.next_center = f.scenario->task.goal->position;
  }
  const Eigen::Vector3d p = f.vehicle.state().position;
  {
    std::lock_guard lock(map_mutex);
    if (map_flight == f.flight) scene.voxels = map_display;
  }
  if (const auto& plan = f.runtime->lastPlan(); plan && plan->intent.valid)
    scene.topology = plan->intent.path.path;
  const traj::Trajectory& traj = f.runtime->trajectory();
  for (double tau = 0.0; traj.pieceCount() > 0 && tau <= traj.duration(); tau += 0.05)
    scene.planned.push_back(traj.position(tau));
  scene.flown = f.flown;
  scene.flown.push_back(p);
  sink(Topic::kScene, f.ns(f.t), sceneUpdateJson(f.ns(f.t), scene));
}

void Session::Impl::publishMetrics(Flight& f) {
  SessionMetricsMessage m;
  m.t = f.t;
  m.scenario = f.scenario->name;
  m.flight = f.flight;
  m.passed = f.course.passed;
  m.resolved = f.course.resolved;
  m.total = f.course.total;
  m.collisions = f.collisions;
  m.min_clearance = f.min_clearance;
  const eval::SpeedResult speed = eval::speed(f.samples);
  m.mean_speed = speed.mean;
  m.mean_desired_speed = speed.mean_desired;
  m.finish_time = eval::finishTime(f.course, f.scenario->task.goal, f.samples);
  m.distance = f.distance;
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
  m.video_frames = video_frames;
  sink(Topic::kSessionMetrics, f.ns(f.t), sessionMetricsJson(m));
}

// ---- The mapper thread
// ----------------------------------------------------------------------------

void Session::Impl::mapLoop() {
  const geometry::CameraModel& camera = config.depth_camera;
  std::optional<map::GlobalMap> global;
  int flight_of_map = -1;
  for (;;) {
    MapRequest r;
    {
      std::unique_lock lock(map_mutex);
      map_wake.wait(lock, [&] { return map_quit || map_request.has_value(); });
      if (map_quit) return;
      r = std::move(*map_request);
      map_request.reset();
    }
    if (r.flight != flight_of_map || !global) {  // a new flight maps afresh
      global.emplace();
      flight_of_map = r.flight;
    }
    const std::vector<Eigen::Vector3f> points =
        map::depthToWorldPoints(r.frame.image, camera, r.frame.pose);
    const Eigen::Vector3d origin =
        (r.frame.pose.worldFromBody() * camera.body_from_camera).translation();
    global->insertScan(points, origin);
    std::vector<SceneVoxel> display;
    for (const map::DisplayVoxel& v : global->occupiedForDisplay(config.max_scene_voxels))
      display.push_back({v.center, v.size});
    std::lock_guard lock(map_mutex);
    map_flight = flight_of_map;
    map_display = std::move(display);
  }
}

// ---- The video thread
// -----------------------------------------------------------------------------

void Session::Impl::videoLoop() {
  const geometry::CameraModel& fpv = config.fpv_camera;
  sim::RenderConfig render;
  render.threads = config.render_threads;
  for (;;) {
    FrameRequest r;
    {
      std::unique_lock lock(video_mutex);
      video_wake.wait(lock, [&] { return video_quit || frame_request.has_value(); });
      if (video_quit) return;
      r = std::move(*frame_request);
      frame_request.reset();
    }
    const link::RgbImage image = sim::renderFpv(r.scenario->world, fpv, r.pose, {}, render);
    std::string jpeg = encodeJpeg(image, config.jpeg_quality);
    // The annotations, projected with the frame's own pose.
    const Eigen::Isometry3d camera_from_world =
        (r.pose.worldFromBody() * fpv.body_from_camera).inverse();
    auto project = [&](const Eigen::Vector3d& w) -> std::optional<Eigen::Vector2d> {
      Eigen::Vector2d px;
      if (!fpv.project(camera_from_world * w, px)) return std::nullopt;
      return px;
    };
    FpvAnnotations a;
    if (r.raw_gaze) {
      a.raw_gaze = r.raw_gaze->pixel;
      a.raw_confidence = r.raw_gaze->confidence;
    }
    if (r.fixation.state != intent::GazeState::kLost) {
      a.fixation = r.fixation.pixel;
      a.fixation_state = intent::toString(r.fixation.state);
      a.fixation_support = r.fixation.support;
      a.fixation_window = r.fixation_window;
    }
    for (const Eigen::Vector3d& w : r.waypoints) {
      if (auto px = project(w)) a.waypoints.push_back(*px);
    }
    if (r.local_target) a.local_target = project(*r.local_target);
    std::vector<Eigen::Vector2d> piece;
    for (const Eigen::Vector3d& w : r.trajectory) {
      if (auto px = project(w); px && std::abs(px->x()) < 4 * fpv.intrinsics.width &&
                                std::abs(px->y()) < 4 * fpv.intrinsics.height) {
        piece.push_back(*px);
      } else if (!piece.empty()) {
        a.trajectory.push_back(std::move(piece));
        piece.clear();
      }
    }
    if (!piece.empty()) a.trajectory.push_back(std::move(piece));
    sink(Topic::kFpvImage, r.ns, compressedImageJson(r.ns, "fpv", jpeg));
    sink(Topic::kFpvAnnotations, r.ns, imageAnnotationsJson(r.ns, a));
    ++video_frames;
  }
}

}  // namespace gpa::session
