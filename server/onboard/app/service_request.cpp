#include "server/onboard/app/service_request.hpp"

#include <nlohmann/json.hpp>

namespace gpa::app {

std::string parseServiceRequest(std::string_view request, nlohmann::json& out) {
  out = nlohmann::json::object();
  if (request.empty()) return {};
  try {
    out = nlohmann::json::parse(request);
  } catch (const nlohmann::json::exception& e) {
    return "request: not JSON: " + std::string(e.what());
  }
  if (!out.is_object()) return "request: expected a JSON object";
  return {};
}

}  // namespace gpa::app
