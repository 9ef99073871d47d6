#include "server/onboard/runtime/runtime_config_io.hpp"

#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/files/config_visitor.hpp"
#include "server/files/optimizer_config_io.hpp"
#include "server/files/problem_io.hpp"

namespace gpa::runtime {
namespace {

using fields::Field;
using nlohmann::json;
using server::ConfigReader;
using server::ConfigWriter;

// Each config struct's fields, listed once for both directions: v(key, member) for a value,
// v.section(key, fn) for a nested struct.
template <class V>
void visit(V& v, intent::GazeFilterConfig& c) {
  v("window", c.window);
  v("min_confidence", c.min_confidence);
  v("fixation_radius_px", c.fixation_radius_px);
  v("shift_min_samples", c.shift_min_samples);
  v("shift_min_duration", c.shift_min_duration);
  v("max_age", c.max_age);
}
template <class V>
void visit(V& v, intent::RegistrationConfig& c) {
  v("min_range", c.min_range);
  v("max_range", c.max_range);
  v("step", c.step);
  v("surface_tolerance", c.surface_tolerance);
}
template <class V>
void visit(V& v, intent::TopologicalPathConfig& c) {
  v("min_depth", c.min_depth);
  v("max_depth", c.max_depth);
  v("pixel_stride", c.pixel_stride);
  v("eps", c.eps);
  v("min_points", c.min_points);
  v("min_cluster_area", c.min_cluster_area);
  v("ground_height", c.ground_height);
  v("min_waypoint_spacing", c.min_waypoint_spacing);
}
template <class V>
void visit(V& v, intent::LocalTargetConfig& c) {
  v("perception_range", c.perception_range);
  v("standoff", c.standoff);
  v("min_range", c.min_range);
  v("clearance", c.clearance);
  v("surface_distance", c.surface_distance);
  v("step", c.step);
  v("max_shift", c.max_shift);
  v("pass_shift", c.pass_shift);
  v("pass_clearance", c.pass_clearance);
}
template <class V>
void visit(V& v, intent::IntentConfig& c) {
  v.section("filter", [&](V& s) { visit(s, c.filter); });
  v.section("registration", [&](V& s) { visit(s, c.registration); });
  v.section("topology", [&](V& s) { visit(s, c.topology); });
  v.section("target", [&](V& s) { visit(s, c.target); });
  v.section("throttle", [&](V& s) {
    s("max_speed", c.throttle.max_speed);
    s("deadzone", c.throttle.deadzone);
  });
  v.section("rc", [&](V& s) {
    s("deadzone", c.rc.deadzone);
    s("frame_hold", c.rc.frame_hold);
  });
}
template <class V>
void visit(V& v, map::LocalGridConfig& c) {
  v("size", c.size);
  v("resolution", c.resolution);
  v("prob_hit", c.prob_hit);
  v("prob_miss", c.prob_miss);
  v("clamp_min", c.clamp_min);
  v("clamp_max", c.clamp_max);
  v("occupied_threshold", c.occupied_threshold);
  v("pixel_skip", c.pixel_skip);
  v("min_range", c.min_range);
  v("max_range", c.max_range);
  v("early_stop_run", c.early_stop_run);
  v("surface_thickness", c.surface_thickness);
  v("skip_shared_end_voxels", c.skip_shared_end_voxels);
  v("inflation_radius", c.inflation_radius);
  v("virtual_floor", c.virtual_floor);
  v("virtual_ceiling", c.virtual_ceiling);
}
template <class V>
void visit(V& v, planner::PlannerConfig& c) {
  v("bspline", c.bspline);
  v.section("intent", [&](V& s) { visit(s, c.intent); });
  v.section("grid", [&](V& s) { visit(s, c.grid); });
  v.optimizer("optimizer", c.optimizer);
  v("window_lead", c.window_lead);
  v("voxel_allowance", c.voxel_allowance);
  v.section("search", [&](V& s) {
    s("max_expansions", c.search.max_expansions);
    s("heuristic_weight", c.search.heuristic_weight);
    s("unknown_cost_factor", c.search.unknown_cost_factor);
    s("min_vertex_spacing", c.search.min_vertex_spacing);
  });
}
template <class V>
void visit(V& v, RuntimeConfig& c) {
  v.section("planner", [&](V& s) { visit(s, c.planner); });
  v.section("yaw", [&](V& s) {
    s("max_rate", c.yaw.max_rate);
    s("max_accel", c.yaw.max_accel);
    s("min_distance", c.yaw.min_distance);
  });
  v("stale_input_s", c.stale_input_s);
  v("plan_deadline_s", c.plan_deadline_s);
  v("fly_on_after_failure", c.fly_on_after_failure);
  v("check_horizon_s", c.check_horizon_s);
  v("check_spacing_s", c.check_spacing_s);
  v("brake_deceleration", c.brake_deceleration);
  v("lost_input_stop_s", c.lost_input_stop_s);
  v("new_fixation_px", c.new_fixation_px);
  v("escape_speed", c.escape_speed);
  v("tracking_allowance", c.tracking_allowance);
}

}  // namespace

FlightConfig flightConfigOf(const Runtime& runtime) {
  return {runtime.config(), runtime.planner().depthCamera(), runtime.planner().fpvCamera(),
          runtime.sticksIntent()};
}

std::string flightConfigJson(const FlightConfig& config) {
  json runtime = json::object();
  ConfigWriter w{runtime};
  RuntimeConfig c = config.runtime;  // (visit takes a mutable config; the writer only reads)
  visit(w, c);
  return json{{"runtime", std::move(runtime)},
              {"depth_camera", server::problem::cameraJson(config.depth_camera)},
              {"fpv_camera", server::problem::cameraJson(config.fpv_camera)},
              {"intent", config.rc ? "rc" : "gaze"}}
      .dump();
}

FlightConfig parseFlightConfig(const std::string& json_text) {
  const json doc = server::problem::parseDocument(json_text, "flight config");
  try {
    const Field root(doc);
    root.object().allowOnly({"runtime", "depth_camera", "fpv_camera", "intent"});
    FlightConfig out;
    if (const auto r = root.find("runtime")) {
      ConfigReader reader{r->object()};
      visit(reader, out.runtime);
      r->allowOnly(reader.keys);
    }
    if (const auto d = root.find("depth_camera"))
      out.depth_camera = server::problem::cameraFromJson(*d);
    if (const auto f = root.find("fpv_camera"))
      out.fpv_camera = server::problem::cameraFromJson(*f);
    if (const auto i = root.find("intent")) out.rc = i->oneOf({"gaze", "rc"}) == 1;
    if (const std::string e = validate(out.runtime); !e.empty())
      throw server::InputError("flight config: runtime." + e);
    return out;
  } catch (const fields::FieldError& e) {
    throw server::InputError(std::string("flight config: ") + e.what());
  }
}

}  // namespace gpa::runtime
