// Offline re-planning of a recorded flight (gpa-plan replay): a runtime built from the flight's
// config (or a changed one) is handed the recorded inputs tick by tick, as its sources handed them
// over in flight (recorded_flight.hpp), and each of its replans and setpoints is compared with the
// recorded one. With the recorded config every replan and every setpoint comes out the same to the
// bit (the planner is deterministic, its inputs are kept exactly).
//
// Open loop: the depth frames, their poses and the operator's inputs are the recorded flight's.
// With a changed config the re-run's trajectory parts from the flown one, and its replans still
// see the frames taken where the drone really flew; the report says how far the two part
// (setpoint distance), which bounds how much the comparison means.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "server/offline/plan/recorded_flight.hpp"

namespace gpa::server {

struct ReplanComparison {
  double t = 0.0;
  std::string recorded, rerun;  // the /plan/stats messages ("" on the side that did not replan)
  std::vector<std::string> differing;  // keys that differ (stage times aside), "cost.visibility"
};

struct FlightReplan {
  std::vector<std::string> config_changes;  // "runtime.planner.optimizer.weights.visibility: ..."
  int ticks = 0;
  int setpoints_identical = 0;
  double max_setpoint_distance = 0.0;  // m, between the re-run's and the recorded positions
  std::optional<double> first_setpoint_difference_t;
  int recorded_replans = 0, rerun_replans = 0, replans_identical = 0;
  std::vector<ReplanComparison> replans;  // paired by their tick, in order
  // Within the recording's complete inputs: every replan and setpoint the same to the bit.
  bool reproduced = false;
  runtime::RuntimeStats rerun_stats;
};

// Throws std::invalid_argument on a config the runtime refuses.
FlightReplan replanFlight(const RecordedFlight& flight, const runtime::RuntimeConfig& config);

// gpa-plan replay's report: the flight, the comparison's totals and each replan's pair.
std::string flightReplanJson(const RecordedFlight& flight, const FlightReplan& replan);

}  // namespace gpa::server
