#include "server/onboard/session/messages.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>

namespace gpa::session {
namespace {

using json = nlohmann::json;

json timeJson(std::uint64_t ns) {
  return {{"sec", ns / 1000000000ull}, {"nsec", ns % 1000000000ull}};
}
json vec3(const Eigen::Vector3d& p) { return {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}; }
json quat(const Eigen::Quaterniond& q) {
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
json color(double r, double g, double b, double a = 1.0) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
json point2(const Eigen::Vector2d& pixel) {
  return {{"x", pixel.x() + 0.5}, {"y", pixel.y() + 0.5}};
}
json pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return {{"position", vec3(p)}, {"orientation", quat(q)}};
}
json optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
// A finite number or null (JSON has no NaN; a metric with nothing to measure is null).
json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A JSON Schema of an object with the given properties (each {"type": ...} or richer).
ChannelSchema objectSchema(const std::string& name, const std::string& title, json properties) {
  json s = {{"title", title}, {"type", "object"}, {"properties", std::move(properties)}};
  return {name, s.dump()};
}
const json kTime = {
    {"type", "object"},
    {"properties", {{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}}};
const json kVec3 = {
    {"type", "object"},
    {"properties",
     {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}, {"z", {{"type", "number"}}}}}};
const json kQuat = {{"type", "object"},
                    {"properties",
                     {{"x", {{"type", "number"}}},
                      {"y", {{"type", "number"}}},
                      {"z", {{"type", "number"}}},
                      {"w", {{"type", "number"}}}}}};

}  // namespace

std::string base64Encode(std::string_view bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const auto n = (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16) |
                   (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8) |
                   static_cast<unsigned char>(bytes[i + 2]);
    out.push_back(kAlphabet[(n >> 18) & 63]);
    out.push_back(kAlphabet[(n >> 12) & 63]);
    out.push_back(kAlphabet[(n >> 6) & 63]);
    out.push_back(kAlphabet[n & 63]);
  }
  if (i < bytes.size()) {
    std::uint32_t n = static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i])) << 16;
    const bool two = i + 1 < bytes.size();
    if (two) n |= static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[i + 1])) << 8;
    out.push_back(kAlphabet[(n >> 18) & 63]);
    out.push_back(kAlphabet[(n >> 12) & 63]);
    out.push_back(two ? kAlphabet[(n >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

std::optional<std::string> base64Decode(std::string_view text) {
  if (text.size() % 4 != 0) return std::nullopt;
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    const int pad = last ? (text[i + 3] == '=') + (text[i + 2] == '=' && text[i + 3] == '=') : 0;
    std::uint32_t n = 0;
    for (int k = 0; k < 4; ++k) {
      const int v = k >= 4 - pad ? 0 : value(text[i + static_cast<std::size_t>(k)]);
      if (v < 0) return std::nullopt;
      n = (n << 6) | static_cast<std::uint32_t>(v);
    }
    out.push_back(static_cast<char>((n >> 16) & 0xFF));
    if (pad < 2) out.push_back(static_cast<char>((n >> 8) & 0xFF));
    if (pad < 1) out.push_back(static_cast<char>(n & 0xFF));
  }
  return out;
}

// ---- Schemas -----------------------------------------------------------------------------------

ChannelSchema vehicleStateSchema() {
  return objectSchema(
      "gpa.VehicleState",
      "The vehicle's state: simulation time t (s), position p and velocity v (world, m and m/s), "
      "attitude q, speed, the throttle's desired speed, the runtime's mode and why",
      {{"t", {{"type", "number"}}},
       {"p", kVec3},
       {"v", kVec3},
       {"q", kQuat},
       {"speed", {{"type", "number"}}},
       {"desired_speed", {{"type", "number"}}},
       {"throttle", {{"type", "number"}}},
       {"mode", {{"type", "string"}, {"enum", {"hover", "flying", "braking"}}}},
       {"mode_reason", {{"type", "string"}}},
       {"run_state", {{"type", "string"}, {"enum", {"ready", "running", "stopped", "finished"}}}},
       {"scenario", {{"type", "string"}}},
       {"flight", {{"type", "integer"}}},
       {"intent", {{"type", "string"}, {"enum", {"gaze", "rc"}}}},
       {"perception_aware", {{"type", "boolean"}}},
       {"clearance", {{"type", {"number", "null"}}}}});
}

ChannelSchema cameraCalibrationSchema() {
  const json numbers = {{"type", "array"}, {"items", {{"type", "number"}}}};
  return objectSchema("foxglove.CameraCalibration", "Camera calibration parameters",
                      {{"timestamp", kTime},
                       {"frame_id", {{"type", "string"}}},
                       {"width", {{"type", "integer"}}},
                       {"height", {{"type", "integer"}}},
                       {"distortion_model", {{"type", "string"}}},
                       {"D", numbers},
                       {"K", numbers},
                       {"R", numbers},
                       {"P", numbers}});
}

std::string cameraCalibrationJson(std::uint64_t ns, const std::string& frame_id, int width,
                                  int height, double fx, double fy, double cx, double cy) {
  return json{{"timestamp", timeJson(ns)},
              {"frame_id", frame_id},
              {"width", width},
              {"height", height},
              {"distortion_model", ""},
              {"D", json::array()},
              {"K", {fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0}},
              {"R", {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}},
              {"P", {fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0}}}
      .dump();
}

ChannelSchema frameTransformSchema() {
  return objectSchema("foxglove.FrameTransform",
                      "A transform between two reference frames in 3D space",
                      {{"timestamp", kTime},
                       {"parent_frame_id", {{"type", "string"}}},
                       {"child_frame_id", {{"type", "string"}}},
                       {"translation", kVec3},
                       {"rotation", kQuat}});
}

ChannelSchema compressedImageSchema() {
  return objectSchema("foxglove.CompressedImage", "A compressed image",
                      {{"timestamp", kTime},
                       {"frame_id", {{"type", "string"}}},
                       {"data", {{"type", "string"}, {"contentEncoding", "base64"}}},
                       {"format", {{"type", "string"}}}});
}

ChannelSchema imageAnnotationsSchema() {
  const json point2 = {{"type", "object"},
                       {"properties", {{"x", {{"type", "number"}}}, {"y", {{"type", "number"}}}}}};
  const json rgba = {{"type", "object"},
                     {"properties",
                      {{"r", {{"type", "number"}}},
                       {"g", {{"type", "number"}}},
                       {"b", {{"type", "number"}}},
                       {"a", {{"type", "number"}}}}}};
  const json circle = {{"type", "object"},
                       {"properties",
                        {{"timestamp", kTime},
                         {"position", point2},
                         {"diameter", {{"type", "number"}}},
                         {"thickness", {{"type", "number"}}},
                         {"fill_color", rgba},
                         {"outline_color", rgba}}}};
  const json points = {{"type", "object"},
                       {"properties",
                        {{"timestamp", kTime},
                         {"type",
                          {{"type", "integer"},
                           {"description", "1 POINTS, 2 LINE_LOOP, 3 LINE_STRIP, 4 LINE_LIST"}}},
                         {"points", {{"type", "array"}, {"items", point2}}},
                         {"outline_color", rgba},
                         {"outline_colors", {{"type", "array"}, {"items", rgba}}},
                         {"fill_color", rgba},
                         {"thickness", {{"type", "number"}}}}}};
  const json text = {{"type", "object"},
                     {"properties",
                      {{"timestamp", kTime},
                       {"position", point2},
                       {"text", {{"type", "string"}}},
                       {"font_size", {{"type", "number"}}},
                       {"text_color", rgba},
                       {"background_color", rgba}}}};
  return objectSchema("foxglove.ImageAnnotations", "Array of annotations for a 2D image",
                      {{"circles", {{"type", "array"}, {"items", circle}}},
                       {"points", {{"type", "array"}, {"items", points}}},
                       {"texts", {{"type", "array"}, {"items", text}}}});
}

ChannelSchema sceneUpdateSchema() {
  const json entity = {{"type", "object"},
                       {"properties",
                        {{"timestamp", kTime},
                         {"frame_id", {{"type", "string"}}},
                         {"id", {{"type", "string"}}},
                         {"lifetime", kTime},
                         {"frame_locked", {{"type", "boolean"}}},
                         {"cubes", {{"type", "array"}}},
                         {"cylinders", {{"type", "array"}}},
                         {"lines", {{"type", "array"}}},
                         {"spheres", {{"type", "array"}}}}}};
  return objectSchema(
      "foxglove.SceneUpdate", "An update to the entities displayed in a 3D scene",
      {{"deletions", {{"type", "array"}}}, {"entities", {{"type", "array"}, {"items", entity}}}});
}

ChannelSchema planStatsSchema() {
  json p = {{"t", {{"type", "number"}}},
            {"status", {{"type", "string"}, {"enum", {"planned", "hover", "failed"}}}},
            {"reason", {{"type", "string"}}},
            {"iterations", {{"type", "integer"}}},
            {"restarts", {{"type", "integer"}}},
            {"searched_legs", {{"type", "integer"}}},
            {"solve_ms", {{"type", "number"}}},
            {"esdf_ms", {{"type", "number"}}},
            {"intent_ms", {{"type", "number"}}},
            {"optimize_ms", {{"type", "number"}}},
            {"cpu_ms", {{"type", "number"}}},
            {"esdf_cpu_ms", {{"type", "number"}}},
            {"intent_cpu_ms", {{"type", "number"}}},
            {"optimize_cpu_ms", {{"type", "number"}}},
            {"desired_speed", {{"type", "number"}}},
            {"target_range", {{"type", "number"}}},
            {"target_moved", {{"type", "boolean"}}},
            {"head_clearance", {{"type", "number"}}},
            {"min_clearance", {{"type", "number"}}},
            {"duration", {{"type", {"number", "null"}}}},
            {"gaze_age_ms", {{"type", {"number", "null"}}}},
            {"depth_age_ms", {{"type", "number"}}},
            {"cost", {{"type", {"object", "null"}}}}};
  return objectSchema("gpa.PlanStats",
                      "One replan: its status, the optimiser's iterations, the time per stage (ms) "
                      "and Eq. 7's cost terms",
                      std::move(p));
}

ChannelSchema sessionMetricsSchema() {
  json p = {{"t", {{"type", "number"}}},
            {"scenario", {{"type", "string"}}},
            {"flight", {{"type", "integer"}}},
            {"passed", {{"type", "integer"}}},
            {"resolved", {{"type", "integer"}}},
            {"total", {{"type", "integer"}}},
            {"collisions", {{"type", "integer"}}},
            {"min_clearance", {{"type", {"number", "null"}}}},
            {"mean_speed", {{"type", {"number", "null"}}}},
            {"mean_desired_speed", {{"type", {"number", "null"}}}},
            {"finish_time", {{"type", {"number", "null"}}}},
            {"distance", {{"type", "number"}}},
            {"replans", {{"type", "integer"}}},
            {"planned", {{"type", "integer"}}},
            {"failures", {{"type", "integer"}}},
            {"brakes", {{"type", "integer"}}},
            {"replan_rate", {{"type", "number"}}},
            {"mean_solve_ms", {{"type", "number"}}},
            {"overruns", {{"type", "integer"}}},
            {"video_frames", {{"type", "integer"}}},
            {"gaze_rate", {{"type", {"number", "null"}}}},
            {"gaze_confidence", {{"type", {"number", "null"}}}},
            {"gaze_age_ms", {{"type", {"number", "null"}}}},
            {"gaze_state", {{"type", {"string", "null"}}}}};
  return objectSchema("gpa.SessionMetrics",
                      "The flight's metrics so far (ground truth of the simulator)", std::move(p));
}

ChannelSchema sessionEventsSchema() {
  return objectSchema("gpa.SessionEvent", "Something that happened: kind and a sentence",
                      {{"t", {{"type", "number"}}},
                       {"kind", {{"type", "string"}}},
                       {"message", {{"type", "string"}}}});
}

ChannelSchema gazeInputSchema() {
  json s = {{"title", "The operator's gaze on the FPV image, normalised (origin top-left)"},
            {"type", "object"},
            {"properties",
             {{"u", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
              {"v", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
              {"confidence", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
              {"t", {{"type", "number"}}},
              {"source", {{"type", "string"}}}}},
            {"required", {"u", "v"}}};
  return {"gpa.GazeInput", s.dump()};
}

ChannelSchema throttleInputSchema() {
  json s = {{"title", "The throttle, 0..1"},
            {"type", "object"},
            {"properties",
             {{"value", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}},
              {"t", {{"type", "number"}}}}},
            {"required", {"value"}}};
  return {"gpa.ThrottleInput", s.dump()};
}

ChannelSchema sticksInputSchema() {
  const json stick = {{"type", "number"}, {"minimum", -1}, {"maximum", 1}};
  json s = {{"title",
             "The RC sticks of the RC-only baseline: roll (right +), pitch (forward +), climb (up "
             "+), each -1..1"},
            {"type", "object"},
            {"properties",
             {{"roll", stick}, {"pitch", stick}, {"climb", stick}, {"t", {{"type", "number"}}}}},
            {"required", {"roll", "pitch", "climb"}}};
  return {"gpa.SticksInput", s.dump()};
}

// ---- Messages ----------------------------------------------------------------------------------

std::string vehicleStateJson(const VehicleStateMessage& m) {
  return json{{"t", m.t},
              {"p", vec3(m.p)},
              {"v", vec3(m.v)},
              {"q", quat(m.q)},
              {"speed", m.v.norm()},
              {"desired_speed", m.desired_speed},
              {"throttle", m.throttle},
              {"mode", m.mode},
              {"mode_reason", m.mode_reason},
              {"run_state", m.run_state},
              {"scenario", m.scenario},
              {"flight", m.flight},
              {"intent", m.intent},
              {"perception_aware", m.perception_aware},
              {"clearance", m.clearance ? json(*m.clearance) : json(nullptr)}}
      .dump();
}

std::string frameTransformJson(std::uint64_t ns, const std::string& parent,
                               const std::string& child, const Eigen::Vector3d& translation,
                               const Eigen::Quaterniond& rotation) {
  return json{{"timestamp", timeJson(ns)},
              {"parent_frame_id", parent},
              {"child_frame_id", child},
              {"translation", vec3(translation)},
              {"rotation", quat(rotation)}}
      .dump();
}

std::string compressedImageJson(std::uint64_t ns, const std::string& frame_id,
                                std::string_view jpeg) {
  // Built by hand: the base64 text is most of the message, and nlohmann would copy it twice.
  const std::string data = base64Encode(jpeg);
  std::string out = R"({"timestamp":)" + timeJson(ns).dump() + R"(,"frame_id":)" +
                    json(frame_id).dump() + R"(,"format":"jpeg","data":")";
  out.reserve(out.size() + data.size() + 2);
  out += data;
  out += "\"}";
  return out;
}

std::string imageAnnotationsJson(std::uint64_t ns, const FpvAnnotations& a) {
  const json t = timeJson(ns);
  json circles = json::array(), points = json::array(), texts = json::array();
  const json none = color(0, 0, 0, 0);
  if (a.raw_gaze) {  // the raw sample: a small dot, fainter at low confidence
    circles.push_back(
        {{"timestamp", t},
         {"position", point2(*a.raw_gaze)},
         {"diameter", 8.0},
         {"thickness", 0.0},
         {"fill_color", color(1.0, 0.3, 0.3, 0.3 + 0.6 * std::clamp(a.raw_confidence, 0.0, 1.0))},
         {"outline_color", none}});
  }
  if (a.fixation) {  // the filtered fixation: a ring
    circles.push_back({{"timestamp", t},
                       {"position", point2(*a.fixation)},
                       {"diameter", 36.0},
                       {"thickness", 3.0},
                       {"fill_color", none},
                       {"outline_color", color(0.2, 1.0, 0.4, 0.9)}});
    texts.push_back({{"timestamp", t},
                     {"position", point2(*a.fixation + Eigen::Vector2d(22.0, -22.0))},
                     {"text", a.fixation_window > 0
                                  ? a.fixation_state + " " + std::to_string(a.fixation_support) +
                                        "/" + std::to_string(a.fixation_window)
                                  : a.fixation_state},
                     {"font_size", 14.0},
                     {"text_color", color(0.2, 1.0, 0.4, 1.0)},
                     {"background_color", color(0, 0, 0, 0.4)}});
  }
  for (const auto& piece : a.trajectory) {
    if (piece.size() < 2) continue;
    json pts = json::array();
    for (const Eigen::Vector2d& p : piece) pts.push_back(point2(p));
    points.push_back({{"timestamp", t},
                      {"type", 3},  // LINE_STRIP
                      {"points", std::move(pts)},
                      {"outline_color", color(0.1, 0.8, 1.0, 0.9)},
                      {"outline_colors", json::array()},
                      {"fill_color", none},
                      {"thickness", 3.0}});
  }
  if (!a.waypoints.empty()) {
    json pts = json::array();
    for (const Eigen::Vector2d& p : a.waypoints) pts.push_back(point2(p));
    points.push_back({{"timestamp", t},
                      {"type", 1},  // POINTS
                      {"points", std::move(pts)},
                      {"outline_color", color(1.0, 0.8, 0.1, 1.0)},
                      {"outline_colors", json::array()},
                      {"fill_color", color(1.0, 0.8, 0.1, 1.0)},
                      {"thickness", 10.0}});
  }
  if (a.local_target) {
    circles.push_back({{"timestamp", t},
                       {"position", point2(*a.local_target)},
                       {"diameter", 16.0},
                       {"thickness", 2.0},
                       {"fill_color", color(1.0, 0.5, 0.0, 0.5)},
                       {"outline_color", color(1.0, 0.5, 0.0, 1.0)}});
  }
  return json{
      {"circles", std::move(circles)}, {"points", std::move(points)}, {"texts", std::move(texts)}}
      .dump();
}

namespace {

json entity(std::uint64_t ns, const std::string& id) {
  return {{"timestamp", timeJson(ns)},  {"frame_id", "world"},    {"id", id},
          {"lifetime", timeJson(0)},    {"frame_locked", false},  {"metadata", json::array()},
          {"arrows", json::array()},    {"cubes", json::array()}, {"spheres", json::array()},
          {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()},     {"models", json::array()}};
}

json lineStrip(const std::vector<Eigen::Vector3d>& points, const json& rgba, double thickness) {
  json pts = json::array();
  for (const Eigen::Vector3d& p : points) pts.push_back(vec3(p));
  return {{"type", 0},  // LINE_STRIP
          {"pose", pose(Eigen::Vector3d::Zero())},
          {"thickness", thickness},
          {"scale_invariant", true},
          {"points", std::move(pts)},
          {"color", rgba},
          {"colors", json::array()},
          {"indices", json::array()}};
}

json rgb(const Eigen::Vector3f& c, double a = 1.0) { return color(c.x(), c.y(), c.z(), a); }

// One world primitive as scene primitives into `e` (rings as line loops, gates as their bars).
void addPrimitive(json& e, const sim::World& world, int i, bool next) {
  const sim::Primitive& p = world.primitive(i);
  const json c = next ? color(1.0, 0.85, 0.1, 1.0) : rgb(p.color);
  std::visit(
      [&](const auto& s) {
        using S = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<S, sim::Cylinder>) {
          const double h = s.z_max - s.z_min;
          e["cylinders"].push_back(
              {{"pose", pose(Eigen::Vector3d(s.center.x(), s.center.y(), s.z_min + h / 2))},
               {"size", vec3(Eigen::Vector3d(2 * s.radius, 2 * s.radius, h))},
               {"bottom_scale", 1.0},
               {"top_scale", 1.0},
               {"color", c}});
        } else if constexpr (std::is_same_v<S, sim::Box>) {
          const Eigen::Quaterniond q(Eigen::AngleAxisd(s.yaw, Eigen::Vector3d::UnitZ()));
          e["cubes"].push_back({{"pose", pose(s.center, q)}, {"size", vec3(s.size)}, {"color", c}});
        } else if constexpr (std::is_same_v<S, sim::Ring>) {
          // A circle of 32 segments at the tube's centre line.
          const Eigen::Vector3d n = s.normal.normalized();
          const Eigen::Vector3d a = n.unitOrthogonal(), b = n.cross(a);
          const double r = s.inner_radius + s.thickness / 2;
          std::vector<Eigen::Vector3d> pts;
          for (int k = 0; k <= 32; ++k) {
            const double th = 2 * M_PI * k / 32;
            pts.push_back(s.center + r * (std::cos(th) * a + std::sin(th) * b));
          }
          e["lines"].push_back(lineStrip(pts, c, next ? 6.0 : 4.0));
        } else if constexpr (std::is_same_v<S, sim::Gate>) {
          const Eigen::Quaterniond q(Eigen::AngleAxisd(s.yaw, Eigen::Vector3d::UnitZ()));
          const Eigen::Vector3d side = q * Eigen::Vector3d::UnitY();
          const double hw = s.inner_width / 2 + s.bar_thickness / 2,
                       hh = s.inner_height / 2 + s.bar_thickness / 2;
          const std::vector<Eigen::Vector3d> pts = {
              s.center + hw * side + hh * Eigen::Vector3d::UnitZ(),
              s.center - hw * side + hh * Eigen::Vector3d::UnitZ(),
              s.center - hw * side - hh * Eigen::Vector3d::UnitZ(),
              s.center + hw * side - hh * Eigen::Vector3d::UnitZ(),
              s.center + hw * side + hh * Eigen::Vector3d::UnitZ()};
          e["lines"].push_back(lineStrip(pts, c, next ? 6.0 : 4.0));
        }
        // The floor is the 3D view's ground plane: not drawn.
      },
      p.shape);
}

}  // namespace

std::string sceneUpdateJson(std::uint64_t ns, const SceneContent& s) {
  json entities = json::array();
  if (s.include_world && s.world != nullptr) {
    json obstacles = entity(ns, "obstacles");
    json course = entity(ns, "course");
    for (int i = 0; i < s.world->size(); ++i) {
      const auto it = std::find(s.course.begin(), s.course.end(), i);
      if (it == s.course.end()) {
        addPrimitive(obstacles, *s.world, i, false);
      } else {
        addPrimitive(course, *s.world, i,
                     static_cast<int>(it - s.course.begin()) == s.next_element);
      }
    }
    if (s.next_center) {
      const Eigen::Vector3d& c = *s.next_center;
      char buf[96];
      std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f", c.x(), c.y(), c.z());
      course["metadata"].push_back({{"key", "next_id"}, {"value", s.next_id}});
      course["metadata"].push_back({{"key", "next_center"}, {"value", buf}});
    }
    entities.push_back(std::move(obstacles));
    entities.push_back(std::move(course));
  }
  json map = entity(ns, "map");
  if (!s.voxels.empty()) {
    // One cube a voxel (the caller bounds their number), shaded by height so that depth reads.
    for (const SceneVoxel& v : s.voxels) {
      const double shade = std::clamp(0.45 + 0.15 * v.center.z(), 0.45, 0.85);
      map["cubes"].push_back({{"pose", pose(v.center.cast<double>())},
                              {"size", vec3(Eigen::Vector3d::Constant(v.size))},
                              {"color", color(shade, shade, shade + 0.05, 0.85)}});
    }
  }
  entities.push_back(std::move(map));
  json paths = entity(ns, "paths");
  if (s.planned.size() >= 2)
    paths["lines"].push_back(lineStrip(s.planned, color(0.1, 0.8, 1.0, 1.0), 3.0));
  if (s.flown.size() >= 2)
    paths["lines"].push_back(lineStrip(s.flown, color(1.0, 1.0, 1.0, 0.8), 2.0));
  if (s.topology.size() >= 2)
    paths["lines"].push_back(lineStrip(s.topology, color(1.0, 0.8, 0.1, 1.0), 2.0));
  for (std::size_t k = 1; k + 1 < s.topology.size(); ++k) {  // the waypoints themselves
    paths["spheres"].push_back({{"pose", pose(s.topology[k])},
                                {"size", vec3(Eigen::Vector3d::Constant(0.15))},
                                {"color", color(1.0, 0.8, 0.1, 1.0)}});
  }
  entities.push_back(std::move(paths));
  return json{{"deletions", json::array()}, {"entities", std::move(entities)}}.dump();
}

std::string planStatsJson(const PlanStatsMessage& m) {
  json cost = nullptr;
  if (m.energy) {
    cost = {{"energy", optional(m.energy)},
            {"time", optional(m.time)},
            {"feasibility", optional(m.feasibility)},
            {"collision", optional(m.collision)},
            {"visibility", optional(m.visibility)},
            {"uniformity", optional(m.uniformity)},
            {"speed", optional(m.speed)}};
  }
  return json{{"t", m.t},
              {"status", m.status},
              {"reason", m.reason},
              {"iterations", m.iterations},
              {"restarts", m.restarts},
              {"searched_legs", m.searched_legs},
              {"solve_ms", number(m.esdf_ms + m.intent_ms + m.optimize_ms)},
              {"esdf_ms", number(m.esdf_ms)},
              {"intent_ms", number(m.intent_ms)},
              {"optimize_ms", number(m.optimize_ms)},
              {"cpu_ms", number(m.cpu_ms)},
              {"esdf_cpu_ms", number(m.esdf_cpu_ms)},
              {"intent_cpu_ms", number(m.intent_cpu_ms)},
              {"optimize_cpu_ms", number(m.optimize_cpu_ms)},
              {"desired_speed", number(m.desired_speed)},
              {"target_range", number(m.target_range)},
              {"target_moved", m.target_moved},
              {"head_clearance", number(m.head_clearance)},
              {"min_clearance", number(m.min_clearance)},
              {"duration", optional(m.duration)},
              {"gaze_age_ms", m.gaze_age ? number(*m.gaze_age * 1e3) : json(nullptr)},
              {"depth_age_ms", number(m.depth_age * 1e3)},
              {"cost", std::move(cost)}}
      .dump();
}

std::string sessionMetricsJson(const SessionMetricsMessage& m) {
  return json{{"t", m.t},
              {"scenario", m.scenario},
              {"flight", m.flight},
              {"passed", m.passed},
              {"resolved", m.resolved},
              {"total", m.total},
              {"collisions", m.collisions},
              {"min_clearance", optional(m.min_clearance)},
              {"mean_speed", optional(m.mean_speed)},
              {"mean_desired_speed", optional(m.mean_desired_speed)},
              {"finish_time", optional(m.finish_time)},
              {"distance", m.distance},
              {"replans", m.replans},
              {"planned", m.planned},
              {"failures", m.failures},
              {"brakes", m.brakes},
              {"replan_rate", m.replan_rate},
              {"mean_solve_ms", m.mean_solve_ms},
              {"overruns", m.overruns},
              {"video_frames", m.video_frames},
              {"gaze_rate", optional(m.gaze_rate)},
              {"gaze_confidence", optional(m.gaze_confidence)},
              {"gaze_age_ms", optional(m.gaze_age_ms)},
              {"gaze_state", m.gaze_state.empty() ? json(nullptr) : json(m.gaze_state)}}
      .dump();
}

std::string sessionEventJson(double t, const std::string& kind, const std::string& message) {
  return json{{"t", t}, {"kind", kind}, {"message", message}}.dump();
}

// ---- What the runtime consumed (the recordings) ----

namespace {
const json kNumber = {{"type", "number"}};
const json kVec3Array = {
    {"type", "array"}, {"items", {{"type", "number"}}}, {"minItems", 3}, {"maxItems", 3}};
json array3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

ChannelSchema inputGazeSchema() {
  return objectSchema("gpa.GazeSample", "A gaze sample as the runtime took it (FPV pixels)",
                      {{"timestamp", kTime},
                       {"t", kNumber},
                       {"polled_t", kNumber},
                       {"u", kNumber},
                       {"v", kNumber},
                       {"confidence", kNumber},
                       {"source", {{"type", "string"}}}});
}
ChannelSchema inputThrottleSchema() {
  return objectSchema(
      "gpa.ThrottleSample", "The throttle as the runtime took it (0..1)",
      {{"timestamp", kTime}, {"t", kNumber}, {"polled_t", kNumber}, {"value", kNumber}});
}
ChannelSchema inputSticksSchema() {
  return objectSchema("gpa.SticksSample", "The RC sticks as the runtime took them (-1..1)",
                      {{"timestamp", kTime},
                       {"t", kNumber},
                       {"roll", kNumber},
                       {"pitch", kNumber},
                       {"climb", kNumber}});
}
ChannelSchema rawImageSchema() {
  return objectSchema("foxglove.RawImage", "A raw image",
                      {{"timestamp", kTime},
                       {"frame_id", {{"type", "string"}}},
                       {"width", {{"type", "integer"}}},
                       {"height", {{"type", "integer"}}},
                       {"encoding", {{"type", "string"}}},
                       {"step", {{"type", "integer"}}},
                       {"data", {{"type", "string"}, {"contentEncoding", "base64"}}}});
}
ChannelSchema poseInFrameSchema() {
  return objectSchema(
      "foxglove.PoseInFrame", "A timestamped pose in a named frame",
      {{"timestamp", kTime},
       {"t", kNumber},
       {"frame_id", {{"type", "string"}}},
       {"pose",
        {{"type", "object"}, {"properties", {{"position", kVec3}, {"orientation", kQuat}}}}}});
}
ChannelSchema vehicleSampleSchema() {
  return objectSchema(
      "gpa.VehicleSample", "The vehicle state as the runtime read it: world frame, z up, SI units",
      {{"timestamp", kTime},
       {"t", kNumber},
       {"p", kVec3Array},
       {"v", kVec3Array},
       {"a", kVec3Array},
       {"q", {{"type", "array"}, {"items", kNumber}, {"minItems", 4}, {"maxItems", 4}}},
       {"w", kVec3Array},
       {"armed", {{"type", "boolean"}}}});
}
ChannelSchema setpointSchema() {
  return objectSchema("gpa.TrajectorySetpoint", "The setpoint the runtime commanded",
                      {{"timestamp", kTime},
                       {"t", kNumber},
                       {"p", kVec3Array},
                       {"v", kVec3Array},
                       {"a", kVec3Array},
                       {"j", kVec3Array},
                       {"yaw", kNumber},
                       {"yaw_rate", kNumber}});
}

std::string inputGazeJson(std::uint64_t ns, double t, double polled_t, double u, double v,
                          double confidence, const std::string& source) {
  return json{
      {"timestamp", timeJson(ns)}, {"t", t},          {"polled_t", polled_t}, {"u", u}, {"v", v},
      {"confidence", confidence},  {"source", source}}
      .dump();
}
std::string inputThrottleJson(std::uint64_t ns, double t, double polled_t, double value) {
  return json{{"timestamp", timeJson(ns)}, {"t", t}, {"polled_t", polled_t}, {"value", value}}
      .dump();
}
std::string inputSticksJson(std::uint64_t ns, double t, double roll, double pitch, double climb) {
  return json{
      {"timestamp", timeJson(ns)}, {"t", t}, {"roll", roll}, {"pitch", pitch}, {"climb", climb}}
      .dump();
}
namespace {
// Built by hand: the base64 text is most of the message (as in compressedImageJson).
std::string rawImageJson(std::uint64_t ns, const std::string& frame_id, int width, int height,
                         const char* encoding, int bytes_per_pixel, std::string_view bytes) {
  const std::string data = base64Encode(bytes);
  std::string out = R"({"timestamp":)" + timeJson(ns).dump() + R"(,"frame_id":)" +
                    json(frame_id).dump() + R"(,"width":)" + std::to_string(width) +
                    R"(,"height":)" + std::to_string(height) + R"(,"encoding":")" + encoding +
                    R"(","step":)" + std::to_string(bytes_per_pixel * width) + R"(,"data":")";
  out.reserve(out.size() + data.size() + 2);
  out += data;
  out += "\"}";
  return out;
}
}  // namespace

std::string rawImage16Json(std::uint64_t ns, const std::string& frame_id, int width, int height,
                           const std::vector<std::uint16_t>& pixels) {
  std::string bytes(pixels.size() * 2, '\0');
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    bytes[2 * i] = static_cast<char>(pixels[i] & 0xFF);  // little-endian, as 16UC1 is
    bytes[2 * i + 1] = static_cast<char>(pixels[i] >> 8);
  }
  return rawImageJson(ns, frame_id, width, height, "16UC1", 2, bytes);
}
std::string rawImage32FJson(std::uint64_t ns, const std::string& frame_id, int width, int height,
                            const std::vector<float>& pixels) {
  std::string bytes(pixels.size() * 4, '\0');
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    std::uint32_t b = 0;
    std::memcpy(&b, &pixels[i], 4);
    for (int k = 0; k < 4; ++k) bytes[4 * i + k] = static_cast<char>((b >> (8 * k)) & 0xFF);
  }
  return rawImageJson(ns, frame_id, width, height, "32FC1", 4, bytes);
}
std::string poseInFrameJson(std::uint64_t ns, double t, double polled_t,
                            const std::string& frame_id, const Eigen::Vector3d& position,
                            const Eigen::Quaterniond& orientation) {
  return json{{"timestamp", timeJson(ns)},
              {"t", t},
              {"polled_t", polled_t},
              {"frame_id", frame_id},
              {"pose", pose(position, orientation)}}
      .dump();
}
std::string vehicleSampleJson(std::uint64_t ns, const VehicleSampleMessage& m) {
  return json{{"timestamp", timeJson(ns)}, {"t", m.t},
              {"p", array3(m.p)},          {"v", array3(m.v)},
              {"a", array3(m.a)},          {"q", {m.q.x(), m.q.y(), m.q.z(), m.q.w()}},
              {"w", array3(m.w)},          {"armed", m.armed}}
      .dump();
}
std::string setpointJson(std::uint64_t ns, const SetpointMessage& m) {
  return json{
      {"timestamp", timeJson(ns)}, {"t", m.t},         {"p", array3(m.p)}, {"v", array3(m.v)},
      {"a", array3(m.a)},          {"j", array3(m.j)}, {"yaw", m.yaw},     {"yaw_rate", m.yaw_rate}}
      .dump();
}

}  // namespace gpa::session
