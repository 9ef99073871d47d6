#include "server/session/flight.hpp"

#include <chrono>
#include <utility>

#include "server/eval/trial.hpp"

namespace gpa::session {

std::uint64_t wallNowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

Flight::Flight(std::shared_ptr<const sim::Scenario> s, const SessionConfig& config, int number,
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

}  // namespace gpa::session
