#include "server/offline/plan/plan_io.hpp"

#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/problem_modes.hpp"

namespace gpa::server {

using nlohmann::json;

std::string solvePlanProblem(const std::string& json_text, const traj::OptimizerConfig& config,
                             const std::string& base_dir) {
  const json in = problem::parseDocument(json_text, "problem");
  if (!in.is_object()) throw InputError("problem: expected a JSON object");
  try {
    const fields::Field doc(in);
    const fields::Field mode = doc["mode"];
    const std::string m = mode.string();
    json out;
    if (m == "minco") {
      out = problem::solveMinco(doc);
    } else if (m == "optimize") {
      out = problem::solveOptimize(doc, config, base_dir);
    } else if (m == "intent") {
      out = problem::solveIntent(doc, base_dir);
    } else if (m == "replan") {
      out = problem::solveReplan(doc, config, base_dir);
    } else {
      mode.fail("unknown mode '" + m + "' (minco, optimize, intent, replan)");
    }
    return out.dump();
  } catch (const fields::FieldError& e) {
    throw InputError(e.what());
  }
}

}  // namespace gpa::server
