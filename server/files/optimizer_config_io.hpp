// The planner config files (assets/config/*.json, gpa-plan --config, gpa-server --config): the
// optimiser's settings as JSON, read and written. nlohmann-json stays in the .cpp.
#pragma once

#include <string>

#include "planner/traj/optimizer_config.hpp"
#include "server/files/input_error.hpp"

namespace gpa::server {

// Applies a planner config document on top of `base`; every key is optional, unknown keys are
// errors. Throws InputError.
traj::OptimizerConfig parseOptimizerConfig(const std::string& json_text,
                                           traj::OptimizerConfig base = {});
// Reads a config file (applied on top of `base`); throws InputError naming the file on a missing
// or malformed file.
traj::OptimizerConfig loadOptimizerConfig(const std::string& path, traj::OptimizerConfig base = {});

// The inverse of parseOptimizerConfig: every key, so that parsing it gives `config` back.
std::string optimizerConfigJson(const traj::OptimizerConfig& config);

}  // namespace gpa::server
