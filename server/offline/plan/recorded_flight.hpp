// A recorded flight read back as the runtime took it, tick by tick (gpa-plan replay): from a
// gpa-server or gpa-eval recording (server/README.md, Recording), the inputs the runtime's sources
// handed over at each tick (session/input_taps.hpp), what it commanded, every replan's
// statistics, and the flight config it was built from (attachment config/flight.json).
//
// The ticks come from the file's order: the taps write on the control thread, in the order the
// runtime polls, and a recording keeps the order of arrival; so the inputs between two setpoints
// are those of the second one's tick, and the vehicle state the runtime read there is the newest
// before its setpoint. A depth frame the recording dropped (a slow disk) is a gap: the re-run is
// exact only up to it, and the flight says so.
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "server/onboard/runtime/runtime_config_io.hpp"

namespace gpa::server {

struct RecordedTick {
  double t = 0.0;                             // the tick's time (its setpoint's)
  std::optional<link::VehicleState> vehicle;  // the newest state read by its command
  std::optional<link::DepthFrame> depth;
  std::vector<intent::GazeSample> gaze;
  std::optional<link::ThrottleSample> throttle;
  std::optional<intent::RcSticks> sticks;
  std::optional<std::string> suspend;  // the runtime was suspended (for this) before the tick
  link::TrajectorySetpoint setpoint;   // what the tick commanded
};

struct RecordedFlight {
  std::filesystem::path file;
  runtime::FlightConfig config;
  std::map<std::string, std::map<std::string, std::string>> metadata;  // by record name
  std::vector<RecordedTick> ticks;
  std::vector<std::string> replans;  // each replan's /plan/stats message (JSON), in order
  // Where the file or its inputs end early ("" when whole): a fault of the file, or the first
  // depth frame the recording dropped; inputs_complete_until: the re-run is exact up to this t
  // (the last tick before the gap; else the last tick).
  std::string note;
  double inputs_complete_until = 0.0;
  bool file_complete = false;  // false: cut short (its last replan's statistics may be missing)
};

// Throws InputError naming the file: not a recording (no flight config, no setpoints), or a
// message that does not read.
RecordedFlight readRecordedFlight(const std::filesystem::path& file);

}  // namespace gpa::server
