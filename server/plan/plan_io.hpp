// gpa-plan's JSON problem format (see README "gpa-plan") and the planner config files
// (assets/config/*.json). nlohmann-json stays inside plan_io.cpp.
#pragma once

#include <stdexcept>
#include <string>

#include "planner/traj/optimizer_config.hpp"

namespace gpa::server {

// Bad input: the message names the offending field, e.g. "waypoints[2][1]: expected a number".
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Applies a planner config document on top of `base`; every key is optional, unknown keys are
// errors. Throws InputError.
traj::OptimizerConfig parseOptimizerConfig(const std::string& json_text,
                                           traj::OptimizerConfig base = {});
// Reads a config file; throws InputError naming the file on a missing or malformed file.
traj::OptimizerConfig loadOptimizerConfig(const std::string& path);

// Solves one problem ("mode": "minco" or "optimize") and returns the result document.
std::string solvePlanProblem(const std::string& json_text, const traj::OptimizerConfig& config);

}  // namespace gpa::server
