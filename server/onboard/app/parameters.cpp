#include "server/onboard/app/parameters.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <variant>

#include "server/onboard/session/session.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;

// One tunable setting of the runtime config: where it lives and its range.
struct Tunable {
  const char* name;
  double* (*field)(runtime::RuntimeConfig&);
  double min, max;
};
const std::array<Tunable, 14> kTunables = {{
    {"planner.weights.energy",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.energy; }, 0.0, 1e9},
    {"planner.weights.time",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.time; }, 0.0, 1e9},
    {"planner.weights.feasibility",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.feasibility; }, 0.0, 1e9},
    {"planner.weights.collision",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.collision; }, 0.0, 1e9},
    {"planner.weights.visibility",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.visibility; }, 0.0, 1e9},
    {"planner.weights.uniformity",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.uniformity; }, 0.0, 1e9},
    {"planner.weights.speed",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.speed; }, 0.0, 1e9},
    {"planner.drone_radius",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.drone_radius; }, 0.05, 1.0},
    {"planner.safety_margin",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.safety_margin; }, 0.0, 1.0},
    {"planner.throttle.max_speed",
     [](runtime::RuntimeConfig& c) { return &c.planner.intent.throttle.max_speed; }, 0.1, 5.0},
    {"runtime.stale_input_s", [](runtime::RuntimeConfig& c) { return &c.stale_input_s; }, 0.05,
     5.0},
    {"runtime.plan_deadline_s", [](runtime::RuntimeConfig& c) { return &c.plan_deadline_s; }, 0.1,
     10.0},
    {"runtime.brake_deceleration", [](runtime::RuntimeConfig& c) { return &c.brake_deceleration; },
     0.5, 10.0},
    {"runtime.lost_input_stop_s", [](runtime::RuntimeConfig& c) { return &c.lost_input_stop_s; },
     0.2, 5.0},
}};

}  // namespace

std::vector<api::Parameter> getParameters(const session::Session& session,
                                          const std::vector<std::string>& names) {
  runtime::RuntimeConfig c = session.runtimeConfig();
  std::vector<api::Parameter> out;
  for (const Tunable& t : kTunables) {
    if (!names.empty() && std::find(names.begin(), names.end(), t.name) == names.end()) continue;
    out.push_back({t.name, *t.field(c)});
  }
  return out;
}

std::string setParameter(session::Session& session, const api::ClientContext& client,
                         const api::Parameter& p,
                         const std::function<void(std::function<void()>)>& post) {
  const auto it = std::find_if(kTunables.begin(), kTunables.end(),
                               [&](const Tunable& t) { return p.name == t.name; });
  if (it == kTunables.end()) return "no such parameter (getParameters lists them)";
  if (!std::holds_alternative<double>(p.value)) return "expected a number";
  const double v = std::get<double>(p.value);
  if (!std::isfinite(v) || v < it->min || v > it->max) {
    return json(v).dump() + " is outside " + json(it->min).dump() + ".." + json(it->max).dump();
  }
  runtime::RuntimeConfig c = session.runtimeConfig();
  *it->field(c) = v;
  if (const std::string e = session.setRuntimeConfig(c); !e.empty()) return e;
  spdlog::info("connection {} set {} = {}", client.id, p.name, v);
  post([&session, name = p.name, v] {
    session.event("parameter", name + " = " + json(v).dump() + " (from the next flight: reset)");
  });
  return {};
}

}  // namespace gpa::app
