#include "server/offline/plan/intent_input.hpp"

#include <limits>
#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/files/input_error.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

intent::IntentConfig intentConfigFromJson(const Field& j, intent::IntentConfig c) {
  j.allowOnly({"perception_range", "filter", "topology", "target", "throttle", "rc"});
  auto group = [&](const char* key,
                   std::initializer_list<std::string_view> known) -> std::optional<Field> {
    const auto g = j.find(key);
    if (g) g->allowOnly(known);
    return g;
  };
  auto set = [](const std::optional<Field>& g, const char* key, double& target, bool allow_zero) {
    if (const auto f = g->find(key)) target = allow_zero ? f->nonNegative() : f->positive();
  };
  if (const auto range = j.find("perception_range")) {
    const Eigen::Vector2d r = range->vec<2>();
    if (!(r(0) >= 0.0 && r(1) > r(0))) range->fail("expected [min, max] with 0 <= min < max");
    c.setPerceptionRange(r(0), r(1));
  }
  if (const auto f = group("filter", {"window", "min_confidence", "fixation_radius_px",
                                      "shift_min_samples", "shift_min_duration", "max_age"})) {
    if (const auto w = f->find("window")) c.filter.window = w->integer(2, 1000);
    if (const auto s = f->find("shift_min_samples"))
      c.filter.shift_min_samples = s->integer(1, 1000);
    set(f, "min_confidence", c.filter.min_confidence, true);
    set(f, "fixation_radius_px", c.filter.fixation_radius_px, false);
    set(f, "shift_min_duration", c.filter.shift_min_duration, true);
    set(f, "max_age", c.filter.max_age, false);
  }
  if (const auto t = group("topology", {"pixel_stride", "eps", "min_points", "min_cluster_area",
                                        "ground_height", "min_waypoint_spacing"})) {
    if (const auto s = t->find("pixel_stride")) c.topology.pixel_stride = s->integer(1, 16);
    if (const auto p = t->find("min_points")) c.topology.min_points = p->integer(1, 9);
    set(t, "eps", c.topology.eps, false);
    set(t, "min_cluster_area", c.topology.min_cluster_area, true);
    set(t, "min_waypoint_spacing", c.topology.min_waypoint_spacing, false);
    if (const auto g = t->find("ground_height")) {
      if (g->isNull()) {
        c.topology.ground_height.reset();
      } else {
        c.topology.ground_height = g->number();
      }
    }
  }
  if (const auto t = group("target", {"standoff", "min_range", "clearance"})) {
    set(t, "standoff", c.target.standoff, true);
    set(t, "min_range", c.target.min_range, true);
    set(t, "clearance", c.target.clearance, true);
  }
  if (const auto t = group("throttle", {"max_speed", "deadzone"})) {
    set(t, "max_speed", c.throttle.max_speed, false);
    set(t, "deadzone", c.throttle.deadzone, true);
  }
  if (const auto r = group("rc", {"deadzone", "frame_hold"})) {
    set(r, "deadzone", c.rc.deadzone, true);
    set(r, "frame_hold", c.rc.frame_hold, true);
  }
  if (const std::string e = intent::validate(c); !e.empty()) throw InputError(j.path() + "." + e);
  return c;
}

IntentInput parseIntentInput(const Field& in, const std::string& base_dir) {
  IntentInput r;
  if (const auto c = in.find("intent")) r.config = intentConfigFromJson(*c, r.config);
  const Field depth = in["depth"];
  depth.object("{image, camera}").allowOnly({"image", "camera"});
  r.frame.camera = cameraFromJson(depth["camera"]);
  r.frame.pose = poseFromJson(in["pose"]);
  r.fpv = r.frame.camera;
  if (const auto fpv = in.find("fpv")) {
    fpv->object("{camera}").allowOnly({"camera"});
    r.fpv = cameraFromJson((*fpv)["camera"]);
  }
  if (static_cast<int>(in.has("gaze")) + static_cast<int>(in.has("rc")) +
          static_cast<int>(in.has("fixation")) !=
      1) {
    in.failAt("gaze", "give one of gaze (samples), fixation (the filtered gaze) or rc (sticks)");
  }
  if (const auto f = in.find("fixation")) {
    f->object("{u, v, t, state, support}").allowOnly({"u", "v", "t", "state", "support"});
    intent::FilteredGaze g;
    g.pixel = Eigen::Vector2d((*f)["u"].number(), (*f)["v"].number());
    g.t = (*f)["t"].number();
    g.state = (*f)["state"].oneOf<intent::GazeState>({{"fixating", intent::GazeState::kFixating},
                                                      {"shifting", intent::GazeState::kShifting},
                                                      {"lost", intent::GazeState::kLost}});
    g.support = (*f)["support"].integer(0, 1000000);
    r.fixation = g;
    r.time = g.t;
  } else if (const auto gaze = in.find("gaze")) {
    if (gaze->size() == 0) gaze->fail("expected at least one sample");
    gaze->each([&](const Field& e) {
      e.object("{t, u, v, confidence}").allowOnly({"t", "u", "v", "confidence"});
      intent::GazeSample sample;
      const Field t = e["t"];
      sample.t = t.number();
      // u, v null: the tracker lost the pupil (a blink); the filter rejects it.
      const Field u = e["u"];
      const Field v = e["v"];
      sample.pixel.x() = u.isNull() ? std::numeric_limits<double>::quiet_NaN() : u.number();
      sample.pixel.y() = v.isNull() ? std::numeric_limits<double>::quiet_NaN() : v.number();
      const auto confidence = e.find("confidence");
      sample.confidence = confidence ? confidence->number(0.0, 1.0) : 1.0;
      if (!r.gaze.empty() && sample.t < r.gaze.back().t) t.fail("samples must come oldest first");
      r.gaze.push_back(sample);
    });
    r.time = r.gaze.back().t;
  } else {
    const Field rc = in["rc"];
    rc.object("{roll, pitch, climb, heading?}").allowOnly({"roll", "pitch", "climb", "heading"});
    intent::RcSticks sticks;
    sticks.roll = rc.find("roll") ? rc["roll"].number(-1.0, 1.0) : sticks.roll;
    sticks.pitch = rc.find("pitch") ? rc["pitch"].number(-1.0, 1.0) : sticks.pitch;
    sticks.climb = rc.find("climb") ? rc["climb"].number(-1.0, 1.0) : sticks.climb;
    r.rc = sticks;
    if (const auto h = rc.find("heading")) r.rc_heading = h->number(-10.0, 10.0);
  }
  if (const auto t = in.find("time")) r.time = t->number();
  r.frame.depth = readDepthImage(depth["image"], r.frame.camera, base_dir);
  return r;
}

FilterRun filterGaze(const IntentInput& in) {
  FilterRun f;
  if (in.fixation) {  // already filtered (a replan snapshot)
    f.gaze = *in.fixation;
    return f;
  }
  intent::GazeFilter filter(in.config.filter);
  for (const intent::GazeSample& s : in.gaze) f.accepted += filter.add(s);
  f.gaze = filter.estimate(in.time);
  f.blinks = filter.blinksRejected();
  return f;
}

json intentReport(const IntentInput& in, const std::optional<FilterRun>& filtered,
                  const intent::Intent& i, double ms) {
  json out;
  out["source"] = in.rc ? "rc" : "gaze";
  if (filtered) {
    const intent::FilteredGaze& g = filtered->gaze;
    out["gaze_filtered"] = {{"u", g.pixel.x()},
                            {"v", g.pixel.y()},
                            {"state", intent::toString(g.state)},
                            {"support", g.support},
                            {"t", g.t}};
    out["gaze_samples"] = {{"given", in.gaze.size()},
                           {"accepted", filtered->accepted},
                           {"blinks_rejected", filtered->blinks}};
  }
  out["valid"] = i.valid;
  if (!i.valid) out["reason"] = i.reason;
  out["clusters"] = json::array();
  out["waypoints"] = json::array();
  out["path"] = json::array();
  out["local_target"] = nullptr;
  out["visibility_target"] = nullptr;
  if (i.valid) {
    out["direction"] = arr3(i.ray.direction);
    if (!in.rc) {
      const intent::GazeRegistration& g = i.registration;
      out["gaze_depth_pixel"] = g.in_depth_image
                                    ? json{{"u", g.depth_pixel.x()}, {"v", g.depth_pixel.y()}}
                                    : json(nullptr);
      out["gaze_point"] = arr3(g.point_world);
      out["hit_surface"] = g.hit_surface;
      for (const intent::Cluster& c : i.topology.clusters) {
        out["clusters"].push_back(
            {{"role", intent::toString(c.role)},
             {"bbox", json::array({c.bbox(0), c.bbox(1), c.bbox(2), c.bbox(3)})},
             {"center", arr3(c.center)},
             {"pixels", c.points},
             {"area", c.area}});
      }
      out["found_margin2"] = i.topology.found_margin2;
      out["visited"] = i.topology.visited;
      out["pixel_stride"] = in.config.topology.pixel_stride;
    }
    out["waypoints"] = polylineJson(i.path.waypoints);
    out["local_target"] = arr3(i.target.point);
    out["visibility_target"] = arr3(i.target.visibility_point);
    out["target_range"] = i.target.range;
    out["target_moved"] = i.target.moved;
    out["target_clear"] = i.target.clear;
    out["path"] = polylineJson(i.path.path);
  }
  out["intent_ms"] = ms;
  return out;
}

}  // namespace gpa::server::problem
