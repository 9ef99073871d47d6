#include "server/offline/eval/trial.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "hardware/sim/sim_sensors.hpp"
#include "hardware/sim/sim_vehicle.hpp"
#include "server/offline/eval/trial_recording.hpp"
#include "server/onboard/record/flight_recorder.hpp"
#include "server/onboard/session/snapshot.hpp"

namespace gpa::eval {
namespace {

// map::Workers::run on threads of its own: work(0) on the caller's, one new thread per other share.
void runOnThreads(int n, const std::function<void(int)>& work) {
  std::vector<std::thread> helpers;
  helpers.reserve(static_cast<std::size_t>(std::max(0, n - 1)));
  for (int k = 1; k < n; ++k) helpers.emplace_back(work, k);
  work(0);
  for (std::thread& h : helpers) h.join();
}

}  // namespace

std::string validate(const TrialConfig& c) {
  if (std::string e = runtime::validate(c.runtime); !e.empty()) return "runtime." + e;
  if (c.desired_speed && !(std::isfinite(*c.desired_speed) && *c.desired_speed > 0.0)) {
    return "desired_speed: must be positive";
  }
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(c.depth_rate)) return "depth_rate: must be positive";
  if (!positive(c.control_rate)) return "control_rate: must be positive";
  if (!positive(c.fpv_rate)) return "fpv_rate: must be positive";
  if (!(std::isfinite(c.settle_s) && c.settle_s >= 0.0)) return "settle_s: must not be negative";
  if (c.time_limit_s && !positive(*c.time_limit_s)) return "time_limit_s: must be positive";
  if (std::string e = validate(c.metrics); !e.empty()) return "metrics." + e;
  if (c.snapshot_every < 0) return "snapshot_every: must not be negative";
  if (c.snapshot_every > 0 && c.snapshot_dir.empty()) return "snapshot_dir: none given";
  return {};
}

TrialResult runTrial(const sim::Scenario& scenario, const TrialConfig& config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("trial config: " + e);
  const auto wall0 = std::chrono::steady_clock::now();
  TrialResult result;
  result.seed = config.seed;
  result.desired_speed = config.desired_speed.value_or(scenario.task.desired_speed);

  runtime::RuntimeConfig runtime_config = scenarioRuntimeConfig(scenario, config.runtime);
  if (!config.visibility) runtime_config.planner.optimizer.weights.visibility = 0.0;
  sim::OperatorConfig operator_config = config.operator_config;
  operator_config.desired_speed = result.desired_speed;
  operator_config.throttle = runtime_config.planner.intent.throttle;
  if (const std::string e = sim::validate(operator_config); !e.empty())
    throw std::invalid_argument("operator: " + e);

  sim::SimVehicle vehicle;
  vehicle.reset(scenario.start.position, scenario.start.yaw, 0.0);
  sim::SimCameraConfig camera_config;
  camera_config.rate = config.depth_rate;
  camera_config.render.threads = 1;  // trials run side by side, one per core (see config.threads)
  // Seeds: the operator from the trial's seed, the depth noise from a stream of its own.
  sim::SimDepthCamera depth(scenario.world, vehicle, config.depth_camera, config.depth_noise,
                            (static_cast<std::uint64_t>(config.seed) << 32) ^ 0x9e3779b97f4a7c15ull,
                            camera_config);
  sim::SimOperator person(scenario, vehicle, config.fpv_camera, config.operator_kind, config.seed,
                          operator_config);
  const bool gaze = config.operator_kind == sim::OperatorKind::kGaze;
  // Recorded: the runtime's sources through the session's input taps (the same values pass).
  std::unique_ptr<TrialRecording> recorded;
  std::unique_ptr<session::TappedVehicle> tapped_vehicle;
  std::unique_ptr<session::TappedDepthCamera> tapped_depth;
  std::unique_ptr<session::TappedThrottleSource> tapped_throttle;
  std::unique_ptr<session::TappedGazeSource> tapped_gaze;
  std::unique_ptr<session::TappedSticksSource> tapped_sticks;
  link::Vehicle* runtime_vehicle = &vehicle;
  link::DepthCamera* runtime_depth = &depth;
  link::ThrottleSource* runtime_throttle = &person.throttle();
  link::GazeSource* runtime_gaze = gaze ? &person.gaze() : nullptr;
  link::SticksSource* runtime_sticks = gaze ? nullptr : &person.sticks();
  if (!config.record_file.empty()) {
    recorded = std::make_unique<TrialRecording>(config.record_file, scenario, config,
                                                result.desired_speed);
    const session::TapOutput& taps = recorded->taps();
    runtime_vehicle =
        (tapped_vehicle = std::make_unique<session::TappedVehicle>(vehicle, taps)).get();
    runtime_depth =
        (tapped_depth = std::make_unique<session::TappedDepthCamera>(depth, taps)).get();
    runtime_throttle =
        (tapped_throttle = std::make_unique<session::TappedThrottleSource>(person.throttle(), taps))
            .get();
    if (runtime_gaze)
      runtime_gaze =
          (tapped_gaze = std::make_unique<session::TappedGazeSource>(*runtime_gaze, taps)).get();
    if (runtime_sticks)
      runtime_sticks =
          (tapped_sticks = std::make_unique<session::TappedSticksSource>(*runtime_sticks, taps))
              .get();
  }
  runtime::Runtime runtime(runtime_config, *runtime_vehicle, *runtime_depth, config.fpv_camera,
                           *runtime_throttle, runtime_gaze, runtime_sticks);
  if (recorded) recorded->attachFlightConfig(runtime);

  RecorderConfig recording;
  recording.fpv_camera = config.fpv_camera;
  recording.fpv_rate = config.fpv_rate;
  recording.settle_s = config.settle_s;
  recording.time_limit_s = config.time_limit_s.value_or(scenario.task.time_limit_s);
  recording.throttle = runtime_config.planner.intent.throttle;
  recording.metrics = config.metrics;
  recording.metrics.drone_radius = runtime_config.planner.optimizer.drone_radius;  // the true one
  FlightRecorder recorder(scenario, recording);
  const double dt = 1.0 / config.control_rate;
  recorder.reserve(static_cast<std::size_t>(std::ceil(recording.time_limit_s / dt)) + 1);
  int lent = 1;
  int snapshot_seen = 0;  // the replans counted when the last snapshot was due
  for (long k = 0;; ++k) {
    const double t = k * dt;
    if (config.threads) {
      if (const int n = std::clamp(config.threads(), 1, 16); n != lent) {
        lent = n;
        depth.setRenderThreads(n);
        runtime.setWorkers(n > 1 ? map::Workers{n, runOnThreads} : map::Workers{});
      }
    }
    vehicle.advanceTo(t);
    if (recorded) runtime_vehicle->state();  // recorded at the control rate
    runtime.tick(t);
    if (recorded) recorded->replans(runtime);
    if (const int n = runtime.stats().replans;
        config.snapshot_every > 0 && n != snapshot_seen && n % config.snapshot_every == 0) {
      char number[16];
      std::snprintf(number, sizeof number, "-r%04d", n);
      session::writeReplanSnapshot(runtime, config.snapshot_dir, config.snapshot_prefix + number);
    }
    snapshot_seen = runtime.stats().replans;
    recorder.tick(t, vehicle.state(), runtime.throttleSample(),
                  runtime.mode() == runtime::Mode::kFlying);
    // A new plan is being flown: the element the operator means to take is its target.
    if (recorder.newPlan(runtime.stats().planned))
      recorder.plan(t, person.follower().nextElement(), runtime.trajectory());
    if (person.done()) recorder.done(t);
    if (!recorder.end(t).empty()) break;
  }
  result.finished = person.done();
  result.end = result.finished ? "finished" : "time limit";
  result.sim_time_s = recorder.samples().back().t;
  result.stats = runtime.stats();
  double replan_ms_sum = 0.0;
  for (const runtime::ReplanRecord& r : result.stats.history) {
    const double ms = r.esdf_ms + r.intent_ms + r.optimize_ms;
    replan_ms_sum += ms;
    result.max_replan_ms = std::max(result.max_replan_ms, ms);
  }
  if (!result.stats.history.empty())
    result.mean_replan_ms = replan_ms_sum / static_cast<double>(result.stats.history.size());
  result.blinks = person.blinks();
  result.glances = person.glances();
  result.saccades = person.saccades();
  result.leads = person.leads();
  result.given_up = person.givenUp();
  result.metrics = recorder.metrics();
  result.trace = recorder.takeTrace();
  if (recorded) {
    if (const std::string e = recorded->finish(result); !e.empty())
      throw std::runtime_error("trial recording " + config.record_file.string() + ": " + e);
  }
  result.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return result;
}

}  // namespace gpa::eval
