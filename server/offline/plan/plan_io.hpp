// gpa-plan's JSON problem format (server/README.md, gpa-plan): one problem solved into its result
// document. The planner config files (optimizer_config_io.hpp) and gpa-server's replan snapshots
// (replan_snapshot.hpp) are part of the same format. nlohmann-json stays in the .cpp files.
#pragma once

#include <string>

#include "server/files/input_error.hpp"
#include "server/files/optimizer_config_io.hpp"
#include "server/files/replan_snapshot.hpp"

namespace gpa::server {

// Solves one problem ("mode": "minco", "optimize", "intent" or "replan") and returns the result
// document. Files the problem names (depth images, map files) are read relative to base_dir when
// not absolute.
std::string solvePlanProblem(const std::string& json_text, const traj::OptimizerConfig& config,
                             const std::string& base_dir = "");

}  // namespace gpa::server
