// gpa-server's parameters (foxglove.websocket.v1 getParameters / setParameters): the tunable
// settings of the runtime config (planner.weights.*, planner.drone_radius, planner.safety_margin,
// planner.throttle.max_speed, runtime.stale_input_s, runtime.plan_deadline_s,
// runtime.brake_deceleration), numbers, each with its range. A value set applies from the next
// flight (a reset): the running flight's map and planner were built with the old ones.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "server/onboard/api/api_server.hpp"

namespace gpa::session {
class Session;
}

namespace gpa::app {

// The named parameters' values (every one when `names` is empty; unknown names are left out).
std::vector<api::Parameter> getParameters(const session::Session& session,
                                          const std::vector<std::string>& names);
// Sets one parameter for the next flights: "" or what is wrong. The session event that tells it
// is handed to `post` (it runs on the worker thread, not the caller's).
std::string setParameter(session::Session& session, const api::ClientContext& client,
                         const api::Parameter& p,
                         const std::function<void(std::function<void()>)>& post);

}  // namespace gpa::app
