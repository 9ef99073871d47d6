// gpa-plan's problem modes (private to server/offline/plan), one file each: each checks its own
// fields (unknown ones are errors) and returns the result document. Errors: fields::FieldError
// naming the field, InputError naming the field and a file.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "planner/traj/optimizer_config.hpp"

namespace gpa::fields {
class Field;
}

namespace gpa::server::problem {

// "minco": the minimum-jerk trajectory through given waypoints in given durations (mode_minco.cpp).
nlohmann::json solveMinco(const fields::Field& in);
// "optimize": the optimiser on analytic obstacles or a map (mode_optimize.cpp).
nlohmann::json solveOptimize(const fields::Field& in, traj::OptimizerConfig config,
                             const std::string& base_dir);
// "intent": the gaze (or RC) intent from one depth image (mode_intent.cpp).
nlohmann::json solveIntent(const fields::Field& in, const std::string& base_dir);
// "replan": one replan of the runtime's planner facade, as gpa-server's snapshots pose it
// (mode_replan.cpp).
nlohmann::json solveReplan(const fields::Field& in, traj::OptimizerConfig config,
                           const std::string& base_dir);

}  // namespace gpa::server::problem
