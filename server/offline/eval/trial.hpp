// One headless trial (gpa-eval): a scenario flown by a simulated operator through the whole
// onboard pipeline on the simulation clock, as fast as the CPU allows and deterministic for a
// seed. One thread steps everything in a fixed order at the control rate (100 Hz): the vehicle's
// physics to the tick's time, then the runtime's tick (sensors, operator, planner, setpoint).
// The depth camera renders from the world at the vehicle's true pose; no FPV video is rendered
// (nobody watches), but the FPV camera's poses are kept at its frame rate for the metrics. The
// trace is recorded by the flight recorder a live session records with (flight_recorder.hpp);
// it and the ground-truth metrics (metrics.hpp) come back with the runtime's statistics.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "hardware/sim/operators.hpp"
#include "hardware/sim/renderer.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/record/metrics.hpp"
#include "server/onboard/record/sim_drone.hpp"
#include "server/onboard/runtime/runtime.hpp"

namespace gpa::eval {

struct TrialConfig {
  sim::OperatorKind operator_kind = sim::OperatorKind::kGaze;
  std::uint32_t seed = 1;               // operator, depth noise (the world: the scenario's)
  std::optional<double> desired_speed;  // m/s; default: the scenario's task
  bool visibility = true;               // false: J_vis off (the perception-unaware ablation)
  runtime::RuntimeConfig runtime;
  sim::OperatorConfig operator_config;  // its desired_speed is set from the above
  geometry::CameraModel depth_camera = defaultDepthCamera();
  geometry::CameraModel fpv_camera = defaultFpvCamera();
  double depth_rate = 10.0;  // Hz (the authors refresh their ESDF at 10 Hz)
  sim::DepthNoise depth_noise = defaultDepthNoise();
  double control_rate = 100.0;         // Hz: vehicle setpoints and runtime ticks
  double fpv_rate = 30.0;              // Hz: FPV poses kept for the metrics
  double settle_s = 0.5;               // s flown on after the operator is done (FlightRecorder)
  std::optional<double> time_limit_s;  // default: the scenario's task
  MetricsConfig metrics;
  // How many threads the trial may use now, asked every tick (empty: 1). Beyond the first they
  // render the depth frames and refresh the ESDF beside the trial's own thread; the run is the
  // same for any count. gpa-eval lends a trial the cores that finished trials left idle.
  std::function<int()> threads;
  // Records the trial into this MCAP file (trial_recording.hpp); "": not recorded.
  std::filesystem::path record_file;
  // Replan snapshots (gpa-plan's replan problems, as gpa-server saves them) of every
  // snapshot_every-th replan into snapshot_dir, named <snapshot_prefix>-r<replan number>
  // (.json and -depth.png); 0: none.
  int snapshot_every = 0;
  std::filesystem::path snapshot_dir;
  std::string snapshot_prefix = "replan";
};
// Empty when valid, else what is wrong.
std::string validate(const TrialConfig& config);

struct TrialResult {
  std::uint32_t seed = 0;
  Trace trace;
  TrialMetrics metrics;
  runtime::RuntimeStats stats;
  bool finished = false;     // the operator reached the end of the course (and the goal)
  std::string end;           // "finished" or "time limit"
  double sim_time_s = 0.0;   // simulated seconds
  double wall_time_s = 0.0;  // real seconds it took
  double desired_speed = 0.0;
  int blinks = 0, glances = 0, saccades = 0;
  int leads = 0, given_up = 0;  // corners the eyes left early, rings and gates given up on
  double mean_replan_ms = 0.0, max_replan_ms = 0.0;  // ESDF + intent + optimisation per replan
};

// Runs one trial of `scenario` (not modified). Throws std::invalid_argument on a bad config.
TrialResult runTrial(const sim::Scenario& scenario, const TrialConfig& config);

}  // namespace gpa::eval
