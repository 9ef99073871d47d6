// A service request's body as gpa-server's and the replay's services take it: empty, or a JSON
// object.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>
#include <string_view>

namespace gpa::app {

// "" when `request` is empty (out: {}) or a JSON object (out: it); else what is wrong with it
// ("request: not JSON: ...", "request: expected a JSON object").
std::string parseServiceRequest(std::string_view request, nlohmann::json& out);

}  // namespace gpa::app
