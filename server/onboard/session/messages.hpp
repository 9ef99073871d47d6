// The JSON messages of gpa-server's channels, as pure functions of plain values (nlohmann-json
// stays in messages.cpp). Foxglove's schemas where they fit (foxglove.CompressedImage,
// ImageAnnotations, FrameTransform, SceneUpdate: field names and enum values as in
// github.com/foxglove/schemas), with the JSON encoding's rules: times as {sec, nsec}, bytes as
// base64. Image annotation coordinates are Foxglove's: pixels from the top-left corner of the
// top-left pixel (our camera model puts pixel centres on integers, so +0.5).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hardware/sim/world.hpp"

namespace gpa::session {

std::string base64Encode(std::string_view bytes);
// None when `text` is not base64 (RFC 4648, padded).
std::optional<std::string> base64Decode(std::string_view text);

// The schema name and JSON Schema text a channel is advertised with.
struct ChannelSchema {
  std::string name, schema;
};
ChannelSchema vehicleStateSchema();
ChannelSchema frameTransformSchema();
ChannelSchema compressedImageSchema();
ChannelSchema imageAnnotationsSchema();
ChannelSchema sceneUpdateSchema();
ChannelSchema planStatsSchema();
ChannelSchema sessionMetricsSchema();
ChannelSchema sessionEventsSchema();
// The client channels' message schemas (server/README.md, Client channels; the console
// advertises them).
ChannelSchema gazeInputSchema();
ChannelSchema throttleInputSchema();
ChannelSchema sticksInputSchema();

struct VehicleStateMessage {
  double t = 0.0;  // s of the flight's simulation clock
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  double desired_speed = 0.0, throttle = 0.0;
  std::string mode, mode_reason, run_state, scenario;
  int flight = 0;
  std::string intent = "gaze";  // "gaze" or "rc" (the RC-only baseline)
  bool perception_aware = true;
  std::optional<double>
      clearance;  // m, the true one (ground truth: the nearest surface minus the drone's radius)
};
std::string vehicleStateJson(const VehicleStateMessage& m);

// foxglove.CameraCalibration of a pinhole camera (no distortion): K, P and R as Foxglove (and
// ROS) define them; the principal point in pixel-centre coordinates, as our camera model's.
ChannelSchema cameraCalibrationSchema();
std::string cameraCalibrationJson(std::uint64_t timestamp_ns, const std::string& frame_id,
                                  int width, int height, double fx, double fy, double cx,
                                  double cy);

std::string frameTransformJson(std::uint64_t timestamp_ns, const std::string& parent,
                               const std::string& child, const Eigen::Vector3d& translation,
                               const Eigen::Quaterniond& rotation);

std::string compressedImageJson(std::uint64_t timestamp_ns, const std::string& frame_id,
                                std::string_view jpeg);

struct FpvAnnotations {  // everything in the FPV camera's pixels (our convention)
  std::optional<Eigen::Vector2d> raw_gaze;  // the newest raw sample
  double raw_confidence = 0.0;
  std::optional<Eigen::Vector2d> fixation;  // the filter's fixation (when not lost)
  std::string fixation_state;               // "fixating", "shifting"
  int fixation_support = 0,
      fixation_window = 0;  // the window's samples that support the fixation, of how many
  std::vector<Eigen::Vector2d> waypoints;  // topology waypoints in front of the camera
  std::optional<Eigen::Vector2d> local_target;
  std::vector<std::vector<Eigen::Vector2d>>
      trajectory;  // the plan, cut at the near plane (fpv_overlay.hpp)
};
std::string imageAnnotationsJson(std::uint64_t timestamp_ns, const FpvAnnotations& a);

struct SceneVoxel {  // a mapped voxel (the global map's, coarser where it was decimated for
                     // display)
  Eigen::Vector3f center = Eigen::Vector3f::Zero();
  float size = 0.1f;
};
struct SceneContent {
  const sim::World* world = nullptr;      // the course and obstacles (as known to the scenario)
  std::vector<int> course;                // course elements (world indices), in order
  int next_element = 0;                   // the course element to take next
  std::vector<SceneVoxel> voxels;         // the global map's occupied voxels
  std::vector<Eigen::Vector3d> topology;  // start, waypoints, local target of the last plan
  std::vector<Eigen::Vector3d> planned, flown;
  bool include_world = true;  // the (static) course and obstacles
  // What to fly through next: the next course element's opening, or the goal once the course is
  // done (the course entity's metadata next_id and next_center "x,y,z"; none when nothing is left).
  std::string next_id;
  std::optional<Eigen::Vector3d> next_center;
};
std::string sceneUpdateJson(std::uint64_t timestamp_ns, const SceneContent& scene);

struct PlanStatsMessage {
  double t = 0.0;
  std::string status, reason;
  int iterations = 0, restarts = 0, searched_legs = 0;
  double esdf_ms = 0.0, intent_ms = 0.0, optimize_ms = 0.0;
  double cpu_ms = 0.0;  // the stages' CPU time on the replanning thread
  double esdf_cpu_ms = 0.0, intent_cpu_ms = 0.0, optimize_cpu_ms = 0.0;  // cpu_ms by stage
  double desired_speed = 0.0, target_range = 0.0, head_clearance = 0.0, min_clearance = 0.0;
  bool target_moved = false;
  std::optional<double> duration;  // s of the planned trajectory
  std::optional<double> gaze_age;  // s (ReplanRecord::gaze_age)
  double depth_age = 0.0;          // s (ReplanRecord::depth_age)
  // Eq. 7's terms (and J_s) of the optimised trajectory, when the optimiser ran.
  std::optional<double> energy, time, feasibility, collision, visibility, uniformity, speed;
};
std::string planStatsJson(const PlanStatsMessage& m);

struct SessionMetricsMessage {
  double t = 0.0;
  std::string scenario;
  int flight = 0;
  int passed = 0, resolved = 0, total = 0, collisions = 0;
  std::optional<double> min_clearance, mean_speed, mean_desired_speed, finish_time;
  double distance = 0.0;
  int replans = 0, planned = 0, failures = 0, brakes = 0;
  double replan_rate = 0.0;    // Hz over the last 5 s
  double mean_solve_ms = 0.0;  // ESDF + intent + optimisation, last 5 s
  long overruns = 0, video_frames = 0;
  // The gaze (a gaze flight; none in an rc flight): samples a second and their mean confidence over
  // the last second, the median age of the replans' gaze over the last 5 s (ms), the filter's
  // state.
  std::optional<double> gaze_rate, gaze_confidence, gaze_age_ms;
  std::string gaze_state;  // fixating, shifting, lost; "" in an rc flight
};
std::string sessionMetricsJson(const SessionMetricsMessage& m);

std::string sessionEventJson(double t, const std::string& kind, const std::string& message);

// What the runtime consumed (session/input_taps.hpp), for the flight recordings. Each carries
// the time it describes twice: "timestamp" (ns since the epoch, Foxglove's) and "t", the flight's
// simulation time in s, exactly as the runtime saw it; the inputs also carry "polled_t", the
// tick at which the runtime took them (so that a re-run hands each over at the same tick).
ChannelSchema inputGazeSchema();      // gpa.GazeSample
ChannelSchema inputThrottleSchema();  // gpa.ThrottleSample
ChannelSchema inputSticksSchema();    // gpa.SticksSample
ChannelSchema rawImageSchema();       // foxglove.RawImage
ChannelSchema poseInFrameSchema();    // foxglove.PoseInFrame (with "t")
ChannelSchema vehicleSampleSchema();  // gpa.VehicleSample
ChannelSchema setpointSchema();       // gpa.TrajectorySetpoint
// u, v: FPV pixels (pixel centres on integers, as the gaze filter takes them).
std::string inputGazeJson(std::uint64_t ns, double t, double polled_t, double u, double v,
                          double confidence, const std::string& source);
std::string inputThrottleJson(std::uint64_t ns, double t, double polled_t, double value);
std::string inputSticksJson(std::uint64_t ns, double t, double roll, double pitch, double climb);
// A 16UC1 image (little-endian, row-major): `pixels` holds width * height values.
std::string rawImage16Json(std::uint64_t ns, const std::string& frame_id, int width, int height,
                           const std::vector<std::uint16_t>& pixels);
// A 32FC1 image (IEEE floats, little-endian, row-major): metres, 0 = no return.
std::string rawImage32FJson(std::uint64_t ns, const std::string& frame_id, int width, int height,
                            const std::vector<float>& pixels);
std::string poseInFrameJson(std::uint64_t ns, double t, double polled_t,
                            const std::string& frame_id, const Eigen::Vector3d& position,
                            const Eigen::Quaterniond& orientation);
struct VehicleSampleMessage {
  double t = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(),
                  a = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  bool armed = true;
};
std::string vehicleSampleJson(std::uint64_t ns, const VehicleSampleMessage& m);
struct SetpointMessage {
  double t = 0.0;
  Eigen::Vector3d p = Eigen::Vector3d::Zero(), v = Eigen::Vector3d::Zero(),
                  a = Eigen::Vector3d::Zero(), j = Eigen::Vector3d::Zero();
  double yaw = 0.0, yaw_rate = 0.0;
};
std::string setpointJson(std::uint64_t ns, const SetpointMessage& m);

}  // namespace gpa::session
