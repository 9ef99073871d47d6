#include "server/offline/eval/operator_config_io.hpp"

#include <fstream>
#include <sstream>

#include "server/files/config_visitor.hpp"

namespace gpa::eval {
namespace {

// The fields, listed once for both directions (server/files/config_visitor.hpp).
template <class V>
void visit(V& v, sim::OperatorConfig& c) {
  v.section("budget", [&](V& s) {
    s("direction_bias_deg", c.budget.direction_bias_deg);
    s("direction_bias_s", c.budget.direction_bias_s);
    s("direction_jitter_deg", c.budget.direction_jitter_deg);
    s("reaction_s", c.budget.reaction_s);
    s("lag_s", c.budget.lag_s);
    s("lead_s", c.budget.lead_s);
    s("give_up_s", c.budget.give_up_s);
  });
  v.section("course", [&](V& s) {
    s("reach_radius", c.reach_radius);
    s("pass_radius", c.pass_radius);
  });
  v.section("look", [&](V& s) {
    s("look_distance", c.look_distance);
    s("probe_half_width", c.probe_half_width);
    s("search_step_deg", c.search_step_deg);
    s("search_max_yaw_deg", c.search_max_yaw_deg);
    s("search_max_pitch_deg", c.search_max_pitch_deg);
    s("look_height_band", c.look_height_band);
    s("fixation_min_s", c.fixation_min_s);
    s("fixation_max_s", c.fixation_max_s);
    s("stuck_after_s", c.stuck_after_s);
    s("stuck_distance", c.stuck_distance);
    s("avoid_deg", c.avoid_deg);
    s("avoid_for_s", c.avoid_for_s);
  });
  v.section("eye", [&](V& s) {
    s("gaze_rate", c.gaze_rate);
    s("saccade_duration_s", c.saccade_duration_s);
    s("saccade_min_deg", c.saccade_min_deg);
    s("blinks_per_minute", c.blinks_per_minute);
    s("blink_duration_s", c.blink_duration_s);
    s("glance_interval_s", c.glance_interval_s);
    s("glance_min_s", c.glance_min_s);
    s("glance_max_s", c.glance_max_s);
    s("glance_min_deg", c.glance_min_deg);
    s("glance_max_deg", c.glance_max_deg);
    s("glance_quiet_distance", c.glance_quiet_distance);
    s("edge_margin", c.edge_margin);
  });
  v.section("hands", [&](V& s) {
    s("throttle_rate", c.throttle_rate);
    s("throttle_ramp_s", c.throttle_ramp_s);
    s("throttle_noise", c.throttle_noise);
    s("start_time", c.start_time);
    s("sticks_rate", c.sticks_rate);
  });
}

}  // namespace

std::string operatorConfigJson(const sim::OperatorConfig& config) {
  nlohmann::json out = nlohmann::json::object();
  server::ConfigWriter w{out};
  sim::OperatorConfig c = config;  // (visit takes a mutable config; the writer only reads)
  visit(w, c);
  return out.dump();
}

sim::OperatorConfig parseOperatorConfig(const std::string& json_text,
                                        const sim::OperatorConfig& base) {
  const nlohmann::json doc = server::problem::parseDocument(json_text, "operator config");
  sim::OperatorConfig out = base;
  try {
    const fields::Field root(doc);
    server::ConfigReader reader{root.object()};
    visit(reader, out);
    root.allowOnly(reader.keys);
  } catch (const fields::FieldError& e) {
    throw server::InputError(std::string("operator config: ") + e.what());
  }
  if (const std::string e = sim::validate(out); !e.empty())
    throw server::InputError("operator config: " + e);
  return out;
}

sim::OperatorConfig loadOperatorConfig(const std::string& path, const sim::OperatorConfig& base) {
  std::ifstream in(path);
  if (!in) throw server::InputError(path + ": cannot open operator config file");
  std::stringstream text;
  text << in.rdbuf();
  try {
    return parseOperatorConfig(text.str(), base);
  } catch (const server::InputError& e) {
    throw server::InputError(path + ": " + e.what());
  }
}

}  // namespace gpa::eval
