#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "hardware/json/field_reader.hpp"
#include "planner/intent/intent.hpp"
#include "server/files/input_error.hpp"
#include "server/offline/plan/intent_input.hpp"
#include "server/offline/plan/problem_modes.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

json solveIntent(const Field& in, const std::string& base_dir) {
  in.allowOnly({"mode", "depth", "fpv", "pose", "gaze", "rc", "time", "intent"});
  const IntentInput input = parseIntentInput(in, base_dir);
  intent::IntentEstimator estimator(input.config);
  std::optional<FilterRun> filtered;
  intent::Intent i;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    if (input.rc) {
      i = estimator.fromRc(*input.rc, input.frame.camera, input.frame.pose, input.frame.depth,
                           nullptr, input.rc_heading);
    } else {
      filtered = filterGaze(input);
      i = estimator.fromGaze(filtered->gaze, input.fpv, input.frame.camera, input.frame.pose,
                             input.frame.depth);
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("depth: ") + e.what());
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return intentReport(input, filtered, i, ms);
}

}  // namespace gpa::server::problem
