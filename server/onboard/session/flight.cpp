#include "server/onboard/session/flight.hpp"

#include <chrono>
#include <utility>

#include "server/onboard/record/sim_drone.hpp"

namespace gpa::session {

std::uint64_t wallNowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

namespace {

FlightOptions withTimeLimit(FlightOptions options, const sim::Scenario& scenario) {
  if (!options.time_limit_s) options.time_limit_s = scenario.task.time_limit_s;
  return options;
}

// The runtime config of the flight: the scenario's (its floor and ceiling), with J_vis off for a
// perception-unaware flight, as eval::runTrial flies it.
runtime::RuntimeConfig flightRuntimeConfig(const sim::Scenario& scenario,
                                           const SessionConfig& config,
                                           const FlightOptions& options) {
  runtime::RuntimeConfig c = eval::scenarioRuntimeConfig(scenario, config.runtime);
  if (!options.perception_aware) c.planner.optimizer.weights.visibility = 0.0;
  return c;
}

// The recorder of a flight: its FPV frames' rate, a trial's settle time (0.5 s), its time limit,
// its throttle and its true drone radius (without the map's allowance).
eval::RecorderConfig recorderConfig(const SessionConfig& config, const FlightOptions& options,
                                    const runtime::RuntimeConfig& runtime_config) {
  eval::RecorderConfig c;
  c.fpv_camera = config.fpv_camera;
  c.fpv_rate = config.fpv_rate;
  c.settle_s = 0.5;
  c.time_limit_s = *options.time_limit_s;
  c.throttle = runtime_config.planner.intent.throttle;
  c.metrics.drone_radius = runtime_config.planner.optimizer.drone_radius;
  return c;
}

}  // namespace

Flight::Flight(std::shared_ptr<const sim::Scenario> s, const SessionConfig& config, int number,
               const FlightOptions& flight_options, const Sink* sink, const Wanted* wanted)
    : scenario(std::move(s)),
      flight_controller(config.flight_controller),
      vehicle(flight_controller ? static_cast<link::Vehicle&>(*flight_controller)
                                : static_cast<link::Vehicle&>(sim_vehicle)),
      steering(!flight_controller),
      inputs(config.fpv_camera),
      throttle(inputs),
      sticks(inputs),
      flight(number),
      epoch_ns(wallNowNs()),
      options(withTimeLimit(flight_options, *scenario)),
      recorder(*scenario,
               recorderConfig(config, options, flightRuntimeConfig(*scenario, config, options))) {
  sim_vehicle.reset(scenario->start.position, scenario->start.yaw, 0.0);
  if (flight_controller && config.radio_throttle)
    radio_throttle = flight_controller->throttleSource();
  sim::SimCameraConfig camera;
  camera.rate = config.depth_rate;
  camera.render.threads = 1;
  if (config.depth_stream) {
    depth = std::make_unique<camera::CapturedDepthCamera>(*config.depth_stream, config.depth_camera,
                                                          config.depth_unit_m, vehicle);
  } else {
    depth = std::make_unique<MillimetreDepthCamera>(std::make_unique<sim::SimDepthCamera>(
        scenario->world, vehicle, config.depth_camera, config.depth_noise,
        (static_cast<std::uint64_t>(config.seed) << 32) ^ 0x9e3779b97f4a7c15ull, camera));
  }
  if (config.fpv_stream)
    fpv =
        std::make_unique<camera::CapturedFpvCamera>(*config.fpv_stream, config.fpv_camera, vehicle);
  const bool gaze = options.intent == sim::OperatorKind::kGaze;
  taps.sink = sink;
  taps.wanted = wanted;
  taps.epoch_ns = &epoch_ns;
  taps.gaze_source = config.gaze_source;
  tapped_vehicle = std::make_unique<TappedVehicle>(vehicle, taps);
  tapped_depth = std::make_unique<TappedDepthCamera>(*depth, taps);
  tapped_gaze = std::make_unique<TappedGazeSource>(inputs, taps);
  tapped_throttle =
      std::make_unique<TappedThrottleSource>(radio_throttle ? *radio_throttle : throttle, taps);
  tapped_sticks = std::make_unique<TappedSticksSource>(sticks, taps);
  runtime = std::make_unique<runtime::Runtime>(flightRuntimeConfig(*scenario, config, options),
                                               *tapped_vehicle, *tapped_depth, config.fpv_camera,
                                               *tapped_throttle, gaze ? tapped_gaze.get() : nullptr,
                                               gaze ? nullptr : tapped_sticks.get());
  last_mode_reason = runtime->modeReason();
  // At rest at the start, as a trial's trace begins at t = 0.
  recorder.start(0.0, vehicle.state().position, scenario->start.yaw);
}

}  // namespace gpa::session
