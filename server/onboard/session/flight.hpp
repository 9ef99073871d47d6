// One flight of a live session: a scenario flown from its start, with everything the control
// thread steps (the simulated vehicle and depth camera, the pilot's inputs, the runtime), its
// flight recorder (eval::FlightRecorder, as a trial's: the trace its report is computed from)
// and the bookkeeping of the channels. Owned and touched by the control thread only, but for
// `inputs`, which any thread may push to.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hardware/camera/captured_cameras.hpp"
#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/sim/scenario.hpp"
#include "hardware/sim/sim_vehicle.hpp"
#include "server/onboard/record/flight_recorder.hpp"
#include "server/onboard/runtime/runtime.hpp"
#include "server/onboard/session/input_taps.hpp"
#include "server/onboard/session/millimetre_depth.hpp"
#include "server/onboard/session/pilot_inputs.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {

std::uint64_t wallNowNs();  // the wall clock, ns since the epoch

struct Flight {
  // At the scenario's start, at rest; options.time_limit_s filled in from the scenario's task.
  // sink, wanted: where the input taps' messages go (null: nowhere); they outlive the flight.
  Flight(std::shared_ptr<const sim::Scenario> scenario, const SessionConfig& config, int number,
         const FlightOptions& options, const Sink* sink = nullptr, const Wanted* wanted = nullptr);
  // The capture time of simulation time t: the flight's start on the wall clock plus t.
  std::uint64_t ns(double t) const {
    return epoch_ns + static_cast<std::uint64_t>(std::llround(t * 1e9));
  }

  std::shared_ptr<const sim::Scenario> scenario;
  sim::SimVehicle sim_vehicle;  // the simulated vehicle, when there is no flight controller
  std::shared_ptr<mavlink::MavlinkVehicle> flight_controller;  // null: simulated
  link::Vehicle& vehicle;  // the one flown: the flight controller's, else sim_vehicle
  // The runtime steers (a flight controller is armed, in our mode, its telemetry fresh; always
  // with the simulated vehicle).
  bool steering = true;
  std::string suspended_for;  // why the runtime is suspended ("" while it steers)
  std::unique_ptr<link::ThrottleSource> radio_throttle;  // the flight controller's RC channel
  std::unique_ptr<link::DepthCamera> depth;        // simulated (in millimetres) or a real camera's
  std::unique_ptr<camera::CapturedFpvCamera> fpv;  // a real FPV camera; null: rendered frames
  PilotInputs inputs;
  PilotThrottle throttle;
  PilotSticks sticks;
  // Between the runtime and its vehicle, depth camera and inputs: what it consumed, recorded.
  TapOutput taps;
  std::unique_ptr<TappedVehicle> tapped_vehicle;
  std::unique_ptr<TappedDepthCamera> tapped_depth;
  std::unique_ptr<TappedGazeSource> tapped_gaze;
  std::unique_ptr<TappedThrottleSource> tapped_throttle;
  std::unique_ptr<TappedSticksSource> tapped_sticks;
  std::unique_ptr<runtime::Runtime> runtime;
  int flight = 0;
  std::uint64_t epoch_ns = 0;
  FlightOptions options;  // time_limit_s filled in
  // The trace, the contact episodes, the course and the end (as a trial's): the report's inputs.
  eval::FlightRecorder recorder;
  std::uint64_t started_at_ns = 0;  // wall clock of the first start
  bool closed = false;              // Session::onFlightClosed told of it
  std::string end;                  // "finished" or "time limit" once it ended by itself
  long k = 0;                       // ticks run
  double t = 0.0;                   // the last tick's time
  RunState state = RunState::kReady;
  // Bookkeeping for the channels and events.
  std::vector<Eigen::Vector3d> flown;  // every 0.1 s
  std::size_t replans_seen = 0;
  int depth_frames_seen = 0;
  double next_map = 0.0;  // time the global map takes its next frame
  runtime::Mode last_mode = runtime::Mode::kHover;
  std::string last_mode_reason;
  int resolved_seen = 0;
  double last_throttle = 0.0;
};

}  // namespace gpa::session
