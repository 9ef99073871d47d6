// One live flight for gpa-server: the scenario's world, the simulated vehicle and depth camera,
// and the onboard runtime, driven by a pilot's gaze and throttle that arrive from the network,
// with everything a console shows streamed out as JSON messages of the channels below.
//
// Threads. The control thread owns the flight: it steps the vehicle's physics and the runtime's
// 100 Hz tick on the simulation clock, paced to the wall clock (real time) or as fast as the CPU
// allows (fast). Pacing the simulation clock, instead of reading the wall clock, keeps the
// flight's physics exact even when a tick runs late (a replan, a depth frame): the simulated
// drone waits for its pilot computer, which a real drone cannot do (there the planner must run
// off the control thread); here the late tick is caught up and counted (overruns). The mapper
// thread (mapper.hpp) feeds the global map (OctoMap, planner/map/global) with the newest depth
// frame a few times a second, for the scene's voxels. The video thread (video.hpp) renders and
// JPEG-encodes the FPV frames the control thread asks for (newest wins: a frame not yet begun is
// replaced by a newer one), so video never delays the loop. Inputs (gaze, throttle, sticks:
// pilot_inputs.hpp) and commands come from any thread through small mutexed slots, stamped with
// the simulation clock as they arrive.
//
// The simulated depth camera delivers whole millimetres (millimetre_depth.hpp), as a D435's
// 16-bit z16 stream does, so a replan snapshot's depth PNG (snapshot.hpp) holds the very image
// the planner saw.
//
// A flight ends by itself 0.5 s after the course is done and the goal reached
// (eval::finishTime), or when its time limit passes: its state becomes finished (the clock stands
// still, the drone holds), a "flight" event tells how, and onFlightEnd's callback gets its
// report (report.hpp). The trace eval::computeMetrics needs is recorded as it flies (every tick,
// every successful replan with the course element it was made for, the pose at every FPV frame).
//
// Output goes through the Sink (publishers.hpp): one call per message, from the control or the
// video thread, with the time the message describes (capture time, ns since the epoch: the
// flight's start on the wall clock plus its simulation time).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hardware/camera/capture_stream.hpp"
#include "hardware/sim/operators.hpp"
#include "hardware/sim/renderer.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/geometry/camera.hpp"
#include "server/onboard/record/metrics.hpp"
#include "server/onboard/runtime/runtime.hpp"
#include "server/onboard/runtime/runtime_config_io.hpp"

namespace gpa::mavlink {
class MavlinkVehicle;
}

namespace gpa::session {

enum class Topic {
  kVehicleState,    // JSON: t, p, v, q, speed, desired_speed, mode, ...
  kTf,              // foxglove.FrameTransform: world -> body
  kFpvImage,        // foxglove.CompressedImage (JPEG)
  kFpvAnnotations,  // foxglove.ImageAnnotations: gaze, topology waypoints, trajectory, local target
  kScene,           // foxglove.SceneUpdate: course, mapped voxels, topology, planned and flown path
  kPlanStats,       // one per replan
  kSessionMetrics,  // once a second
  kSessionEvents,   // mode changes, course elements passed or missed, collisions, commands
  kFlightController,  // JSON, 2 Hz: the MAVLink flight controller's link, mode, battery, texts
  // What the runtime consumed and commanded, as it did (input_taps.hpp): for the flight
  // recordings, made only while Wanted says so.
  kInputGaze,       // every gaze sample polled
  kInputThrottle,   // every throttle sample polled
  kInputSticks,     // every sticks deflection polled
  kInputDepth,      // every depth frame polled (foxglove.RawImage, 16UC1 millimetres) ...
  kInputDepthPose,  // ... and the body pose it was taken at
  kInputVehicle,    // every vehicle state read (the control rate)
  kOutputSetpoint,  // every setpoint commanded
};
inline constexpr int kTopicCount = 16;
const char* topicName(Topic topic);  // "/vehicle/state", ...

struct SessionConfig {
  runtime::RuntimeConfig runtime;  // the scenario's floor and ceiling are added (as in gpa-eval)
  geometry::CameraModel depth_camera;  // default: eval::defaultDepthCamera() (320 x 240)
  geometry::CameraModel fpv_camera;    // default: eval::defaultFpvCamera() (640 x 480)
  double depth_rate = 10.0;            // Hz (what gpa-eval's trials fly with)
  sim::DepthNoise depth_noise;         // default: D435-like, as in gpa-eval
  std::uint32_t seed = 1;              // depth noise
  double control_rate = 100.0;         // Hz
  double fpv_rate = 30.0;              // Hz of FPV frames (with their annotations)
  double state_rate = 50.0;            // Hz of /vehicle/state and /tf
  double scene_rate = 2.0;             // Hz of /scene
  double metrics_rate = 1.0;           // Hz of /session/metrics
  double map_rate = 2.0;   // Hz of depth frames fed to the global map (OctoMap) for /scene
  int jpeg_quality = 80;   // 1..100
  int render_threads = 1;  // the FPV renderer's threads
  bool realtime = true;    // false: the simulation clock runs as fast as the CPU allows
  std::size_t max_scene_voxels = 4000;  // mapped voxels in one /scene message (nearest first)
  std::filesystem::path snapshot_dir;   // replan snapshots go here (default: <temp>/gpa-snapshots)
  // Real cameras (hardware/camera) in place of the simulator's, null: simulated. A real stream's
  // frames are of depth_camera's or fpv_camera's size (the rig's); its depth counts are
  // depth_unit_m metres each. A real FPV camera's frames are published as they come (not at
  // fpv_rate), with the pose at their capture; its state changes are "camera" events.
  std::shared_ptr<camera::CaptureStream> depth_stream, fpv_stream;
  double depth_unit_m = 0.001;
  // A real flight controller over MAVLink (hardware/mavlink) in place of the simulated vehicle;
  // null: simulated. Needs realtime. The planner steers only while it is armed, in our mode and
  // its telemetry is fresh (MavlinkVehicle::steering); otherwise the runtime is suspended (the
  // link streams a hold) and says why. Its events are "vehicle" events, its status the
  // /vehicle/flight_controller channel. radio_throttle: the throttle is the flight controller's
  // RC channel (MavlinkVehicle::throttleSource), not the pilot connection's /operator/throttle.
  std::shared_ptr<mavlink::MavlinkVehicle> flight_controller;
  bool radio_throttle = false;
  std::string gaze_source = "browser";  // what the gaze comes from, as recordings name it
  SessionConfig();
};
std::string validate(const SessionConfig& config);  // empty when valid, else what is wrong

using Sink = std::function<void(Topic topic, std::uint64_t timestamp_ns, std::string payload)>;
// Whether anybody listens to a topic now: FPV frames and scene updates nobody watches are not made.
using Wanted = std::function<bool(Topic topic)>;

// ready: at the start, clock not yet run; finished: the flight ended by itself (the course done
// and the goal reached, or the time limit passed): the clock stands still, a reset is needed.
enum class RunState { kReady, kRunning, kStopped, kFinished };
const char* toString(RunState state);

// How a flight is flown (a volunteer's training run, a comparison): set for the next reset.
struct FlightOptions {
  sim::OperatorKind intent =
      sim::OperatorKind::kGaze;  // kRc: the RC-only baseline (sticks, pushSticks)
  bool perception_aware =
      true;  // false: the optimiser's visibility weight (J_vis) is 0, as in gpa-eval
  std::optional<double>
      time_limit_s;  // s of simulation time; default: the scenario's task.time_limit_s
};
std::string validate(const FlightOptions& options);  // empty when valid, else what is wrong

// One flight's outcome with the ground-truth metrics of the paper (eval::computeMetrics over the
// trace recorded during the flight: every control tick, every successful replan's trajectory with
// the course element it was made for, the body pose at every FPV frame).
struct FlightReport {
  std::string scenario;
  int flight = 0;
  FlightOptions options;    // as flown (time_limit_s filled in with the limit in force)
  std::string end;          // "finished", "time limit" (it ended by itself), else the state now:
                            // "stopped", "running" or "ready"
  double sim_time_s = 0.0;  // the flight's simulation time at the end (or now)
  std::uint64_t started_at_ns =
      0;                       // wall clock (ns since the epoch) when its clock first ran; 0: never
  double desired_speed = 0.0;  // m/s, the scenario's task
  eval::TrialMetrics metrics;
  int replans = 0, failures = 0, brakes = 0;
  runtime::FlightConfig flight_config;  // what its runtime was built from (recordings attach it)
};

struct SessionStatus {
  std::string scenario;
  RunState state = RunState::kReady;
  double t = 0.0;  // simulation seconds of this flight
  int flight = 0;  // counts resets (0: the first flight)
  runtime::Mode mode = runtime::Mode::kHover;
  std::string mode_reason;
  int passed = 0, resolved = 0, total = 0;  // course elements
  int collisions = 0;
  int replans = 0;
  long overruns = 0;      // ticks that ran late by more than a tick (real time only)
  long video_frames = 0;  // FPV frames encoded and sent to the sink
  FlightOptions options;  // of this flight (time_limit_s filled in)
  std::string end;        // "finished" or "time limit" once finished, else ""
};

class Session {
 public:
  // Throws std::invalid_argument on a bad config. The flight waits at the start until start().
  Session(const SessionConfig& config, sim::Scenario scenario, Sink sink, Wanted wanted = {});
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Pilot input (any thread), stamped with the simulation clock on arrival. u, v: the FPV image,
  // normalised (0..1, origin top-left); confidence 0..1; age_s: how long ago the sample was
  // captured (an eye tracker's own capture time, on our clock), so it is stamped with the
  // simulation clock minus its age. throttle 0..1. Return "" or why refused.
  std::string pushGaze(double u, double v, double confidence, double age_s = 0.0);
  std::string pushThrottle(double value);
  // The RC sticks (roll, pitch, climb, each in -1..1): the intent of an rc flight
  // (FlightOptions::intent); kept but unused in a gaze flight.
  std::string pushSticks(double roll, double pitch, double climb);

  // Commands (any thread); each returns once the control thread has carried it out.
  void start();                        // runs the clock (again); a finished flight needs a reset
  void stop();                         // pauses it: the drone hangs where it is, frozen
  void reset();                        // a new flight of the same scenario, at its start, ready
  void reset(sim::Scenario scenario);  // ... of another scenario
  // Saves the next replan (within timeout_s) as gpa-plan's replan problem: a JSON file and its
  // depth PNG in snapshot_dir. Throws std::runtime_error when no replan comes in time (nobody
  // flies) or a file cannot be written.
  struct Snapshot {
    std::filesystem::path problem, depth, voxels;  // the files
    double t = 0.0;                                // the replan's time
    std::string status;                            // its plan status
    std::string pieces;  // its trajectory, as gpa-plan prints it (JSON), "" if none
    Eigen::Vector3d local_target = Eigen::Vector3d::Zero();
    std::vector<Eigen::Vector3d> path;  // its topological path (start, waypoints, local target)
    int iterations = 0, searched_legs = 0;
  };
  Snapshot saveSnapshot(double timeout_s = 3.0);
  // Something for /session/events from outside (the pilot role taken, a parameter set).
  void event(const std::string& kind, const std::string& message);

  // A copy of the planner settings the next flight (and the running one, from its next replan,
  // where the runtime allows) uses; set one: "" or why not.
  runtime::RuntimeConfig runtimeConfig() const;
  std::string setRuntimeConfig(const runtime::RuntimeConfig& config);

  // The options of the next flights (from the next reset, as setRuntimeConfig): "" or why not.
  std::string setFlightOptions(const FlightOptions& options);
  FlightOptions flightOptions() const;      // of the current flight (time_limit_s filled in)
  FlightOptions nextFlightOptions() const;  // as set for the next reset

  // The current flight's report, computed now (on the control thread).
  FlightReport report();
  // Called on the control thread when a flight ends by itself (finished or time limit), after
  // its "flight" event: keep it cheap (hand the report over to another thread).
  void onFlightEnd(std::function<void(const FlightReport&)> callback);
  // Called on the control thread when a flight's clock first runs (start()), and when a flight
  // that has run is over: it ended by itself (after onFlightEnd's callback), a reset replaced it,
  // or the session closes (then on the closing thread). A flight recording lives between them.
  void onFlightStarted(std::function<void(const FlightReport&)> callback);
  void onFlightClosed(std::function<void(const FlightReport&)> callback);

  SessionStatus status() const;
  const SessionConfig& config() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpa::session
