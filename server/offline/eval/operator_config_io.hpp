// The simulated operators' config as a file (gpa-eval --operator-config FILE; every gpa-eval
// report prints the config it flew with): every field of sim::OperatorConfig but the desired speed
// and the throttle's mapping, which come from the run (--desired-speed or the task's, and the
// planner's throttle). The error budget both operators share is its "budget" section. Written
// and read back to the bit; nlohmann-json stays in the .cpp.
#pragma once

#include <string>

#include "hardware/sim/operators.hpp"
#include "server/files/input_error.hpp"

namespace gpa::eval {

// Every key (JSON text).
std::string operatorConfigJson(const sim::OperatorConfig& config);
// The keys a document names, on top of `base`; unknown keys are errors, the result validated.
// Throws server::InputError naming the field ("operator config: budget.lag_s: ...").
sim::OperatorConfig parseOperatorConfig(const std::string& json_text,
                                        const sim::OperatorConfig& base = {});
// ... read from a file; errors name the file.
sim::OperatorConfig loadOperatorConfig(const std::string& path,
                                       const sim::OperatorConfig& base = {});

}  // namespace gpa::eval
