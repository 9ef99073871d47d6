#include "hardware/sim/scenario.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>
#include <sstream>
#include <string_view>

#include "hardware/json/field_reader.hpp"

namespace gpa::sim {
namespace {

using fields::Field;
using nlohmann::json;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr double kDeg = std::numbers::pi / 180.0;

constexpr std::array<std::string_view, 10> kTopLevel = {
    "$schema", "name", "description", "bounds",     "floor",
    "start",   "task", "obstacles",   "generators", "course"};
// The fields every obstacle may have, whatever its kind.
constexpr std::array<std::string_view, 4> kCommonObstacleFields = {"id", "kind", "color",
                                                                   "surprise"};

// [min, max] with 0 < min <= max (or 0 <= min with allow_zero).
Vec2 range(const Field& f, bool allow_zero = false) {
  const Vec2 v = f.vec<2>();
  if (allow_zero ? v(0) < 0.0 : !(v(0) > 0.0))
    f.fail(allow_zero ? "must not be negative" : "must be positive");
  if (v(1) < v(0)) f.fail("max must not be below min");
  return v;
}

Eigen::Vector3f color(const Field& f) {
  const Vec3 v = f.vec<3>();
  if (v.minCoeff() < 0.0 || v.maxCoeff() > 1.0) f.fail("components must lie in [0, 1]");
  return v.cast<float>();
}

Eigen::Vector3f defaultColor(PrimitiveKind kind) {
  switch (kind) {
    case PrimitiveKind::kFloor:
      return {0.45f, 0.45f, 0.42f};
    case PrimitiveKind::kCylinder:
      return {0.42f, 0.30f, 0.18f};
    case PrimitiveKind::kBox:
      return {0.65f, 0.65f, 0.68f};
    case PrimitiveKind::kRing:
      return {1.0f, 0.55f, 0.0f};
    case PrimitiveKind::kGate:
      return {0.85f, 0.10f, 0.10f};
  }
  return {0.6f, 0.6f, 0.6f};
}

Primitive parseObstacle(const Field& o, std::size_t index, const Aabb& bounds) {
  const std::string kind =
      o.allowOnly({"id", "kind", "color", "surprise", "center", "radius", "z", "size", "yaw_deg",
                   "pitch_deg", "normal", "inner_radius", "thickness", "inner_width",
                   "inner_height", "bar_thickness", "bar_depth", "posts"})["kind"]
          .string();
  // Each kind's own fields besides the common ones.
  const auto only = [&o, &kind](std::initializer_list<std::string_view> own) {
    std::vector<std::string_view> known(kCommonObstacleFields.begin(), kCommonObstacleFields.end());
    known.insert(known.end(), own.begin(), own.end());
    o.allowOnly(known, "for a " + kind);
  };
  Primitive p;
  if (kind == "cylinder") {
    only({"center", "radius", "z"});
    Cylinder c;
    c.center = o["center"].vec<2>();
    c.radius = o["radius"].positive();
    c.z_min = 0.0;
    c.z_max = bounds.max.z();
    if (o.has("z")) {
      const Vec2 z = o["z"].vec<2>();
      if (!(z(1) > z(0))) o["z"].fail("max must exceed min");
      c.z_min = z(0);
      c.z_max = z(1);
    } else if (!(c.z_max > c.z_min)) {
      o.fail("z is needed when the bounds have no height");
    }
    p.shape = c;
  } else if (kind == "box") {
    only({"center", "size", "yaw_deg"});
    Box b;
    b.center = o["center"].vec<3>();
    b.size = o["size"].vec<3>();
    if (!(b.size.minCoeff() > 0.0)) o["size"].fail("must be positive");
    b.yaw = o.numberOr("yaw_deg", 0.0) * kDeg;
    p.shape = b;
  } else if (kind == "ring") {
    only({"center", "inner_radius", "thickness", "normal", "yaw_deg", "pitch_deg"});
    Ring r;
    r.center = o["center"].vec<3>();
    r.inner_radius = o["inner_radius"].positive();
    r.thickness = o.positiveOr("thickness", 0.1);
    if (o.has("normal")) {
      if (o.has("yaw_deg") || o.has("pitch_deg"))
        o.fail("give either normal or yaw_deg/pitch_deg, not both");
      r.normal = o["normal"].vec<3>();
      const double n = r.normal.norm();
      if (!(n > 1e-9)) o["normal"].fail("must not be zero");
      r.normal /= n;
    } else {
      r.normal =
          axisFromYawPitch(o.numberOr("yaw_deg", 0.0) * kDeg, o.numberOr("pitch_deg", 0.0) * kDeg);
    }
    p.shape = r;
  } else if (kind == "gate") {
    only({"center", "yaw_deg", "inner_width", "inner_height", "bar_thickness", "bar_depth",
          "posts"});
    Gate g;
    g.center = o["center"].vec<3>();
    g.yaw = o.numberOr("yaw_deg", 0.0) * kDeg;
    g.inner_width = o["inner_width"].positive();
    g.inner_height = o["inner_height"].positive();
    g.bar_thickness = o.positiveOr("bar_thickness", 0.1);
    g.bar_depth = o.positiveOr("bar_depth", 0.1);
    g.posts = o.booleanOr("posts", false);
    p.shape = g;
  } else {
    o["kind"].fail("unknown obstacle kind '" + kind + "' (cylinder, box, ring, gate)");
  }
  p.id = o.has("id") ? o["id"].string() : kind + std::to_string(index);
  if (p.id.empty()) o["id"].fail("must not be empty");
  p.color = o.has("color") ? color(o["color"]) : defaultColor(p.kind());
  p.surprise = o.booleanOr("surprise", false);
  return p;
}

Corridor parseCorridor(const Field& c) {
  c.allowOnly({"points", "half_width"});
  Corridor out;
  const Field pts = c["points"];
  const std::size_t n = pts.size();
  if (n == 0) pts.fail("must hold at least one point");
  for (std::size_t i = 0; i < n; ++i) out.points.push_back(pts[i].vec<2>());
  out.half_width = c["half_width"].positive();
  return out;
}

ForestGenerator parseForest(const Field& g) {
  g.allowOnly({"kind", "seed", "area", "density", "radius", "height", "min_gap",
               "start_clear_radius", "corridor", "color", "id_prefix",
               "max_attempts_per_obstacle"});
  ForestGenerator f;
  f.seed = g["seed"].uint32();
  const Field area = g["area"];
  area.allowOnly({"min", "max"});
  f.area_min = area["min"].vec<2>();
  f.area_max = area["max"].vec<2>();
  if (!((f.area_max - f.area_min).minCoeff() > 0.0)) area["max"].fail("must exceed min");
  f.density = g["density"].positive();
  if (g.has("radius")) f.radius = range(g["radius"]);
  if (g.has("height")) f.height = range(g["height"]);
  f.min_gap = g.nonNegativeOr("min_gap", f.min_gap);
  f.start_clear_radius = g.nonNegativeOr("start_clear_radius", f.start_clear_radius);
  if (g.has("corridor")) f.corridor = parseCorridor(g["corridor"]);
  if (g.has("color")) f.color = color(g["color"]);
  f.id_prefix = g.stringOr("id_prefix", f.id_prefix);
  if (g.has("max_attempts_per_obstacle"))
    f.max_attempts_per_obstacle = g["max_attempts_per_obstacle"].integer(1, 1000000);
  const double count = f.density * (f.area_max - f.area_min).prod();
  if (count > 1e6) g["density"].fail("would generate more than 10^6 obstacles");
  return f;
}

double distanceToPolyline(const Vec2& p, const std::vector<Vec2>& pts) {
  double best = (p - pts.front()).norm();
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const Vec2 a = pts[i - 1], ab = pts[i] - a;
    const double l2 = ab.squaredNorm();
    const double s = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - a - s * ab).norm());
  }
  return best;
}

// Dart throwing in a fixed order from mt19937(seed); uniform numbers as mt19937 output / 2^32 so
// the forest is the same on every standard library.
void generateForest(ForestGenerator& f, World& world, const StartPose& start, const Field& where) {
  const Vec2 ext = f.area_max - f.area_min;
  f.requested = static_cast<int>(std::lround(f.density * ext.prod()));
  f.placed = 0;
  f.first_index = world.size();
  std::mt19937 rng(f.seed);
  const auto uniform = [&rng](double lo, double hi) {
    return lo + (hi - lo) * (static_cast<double>(rng()) * (1.0 / 4294967296.0));
  };
  std::vector<int> existing;
  for (int i = 0; i < world.size(); ++i)
    if (world.primitive(i).kind() != PrimitiveKind::kFloor) existing.push_back(i);
  // Buckets of the placed trees, cell >= the largest centre spacing that can reject.
  const double cell = std::max(2.0 * f.radius(1) + f.min_gap, 1e-3);
  const int bx = std::max(1, static_cast<int>(std::ceil(ext.x() / cell)));
  const int by = std::max(1, static_cast<int>(std::ceil(ext.y() / cell)));
  if (static_cast<double>(bx) * by > 1e7) where.fail("area too large for min_gap and radius");
  std::vector<std::vector<Eigen::Vector3d>> buckets(static_cast<std::size_t>(bx) *
                                                    static_cast<std::size_t>(by));
  const auto bucketOf = [&](double v, double lo, int n) {
    return std::clamp(static_cast<int>((v - lo) / cell), 0, n - 1);
  };
  const long long max_attempts =
      static_cast<long long>(f.max_attempts_per_obstacle) * std::max(f.requested, 1);
  long long attempts = 0;
  while (f.placed < f.requested) {
    if (attempts++ >= max_attempts) {
      where.fail("placed only " + std::to_string(f.placed) + " of " + std::to_string(f.requested) +
                 " obstacles in " + std::to_string(max_attempts) +
                 " attempts (lower density, min_gap or radius)");
    }
    const double x = uniform(f.area_min.x(), f.area_max.x());
    const double y = uniform(f.area_min.y(), f.area_max.y());
    const double r = uniform(f.radius(0), f.radius(1));
    const double h = uniform(f.height(0), f.height(1));
    const Vec2 c(x, y);
    if ((c - start.position.head<2>()).norm() < f.start_clear_radius + r) continue;
    if (f.corridor && distanceToPolyline(c, f.corridor->points) < f.corridor->half_width + r)
      continue;
    const int cx = bucketOf(x, f.area_min.x(), bx), cy = bucketOf(y, f.area_min.y(), by);
    bool ok = true;
    for (int j = std::max(0, cy - 1); ok && j <= std::min(by - 1, cy + 1); ++j)
      for (int i = std::max(0, cx - 1); ok && i <= std::min(bx - 1, cx + 1); ++i)
        for (const Vec3& t : buckets[static_cast<std::size_t>(j) * static_cast<std::size_t>(bx) +
                                     static_cast<std::size_t>(i)])
          if ((c - t.head<2>()).norm() < r + t.z() + f.min_gap) {
            ok = false;
            break;
          }
    // Existing primitives: the distance along the axis (every 0.25 m) keeps r + min_gap.
    for (std::size_t e = 0; ok && e < existing.size(); ++e) {
      const Aabb b = world.primitiveBounds(existing[e]);
      const Vec2 q = c.cwiseMax(b.min.head<2>()).cwiseMin(b.max.head<2>());
      if ((c - q).norm() >= r + f.min_gap || b.min.z() > h + r + f.min_gap) continue;
      const int steps = std::max(1, static_cast<int>(std::ceil(h / 0.25)));
      for (int k = 0; k <= steps; ++k) {
        const Vec3 p(x, y, h * k / steps);
        if (world.primitiveDistance(existing[e], p).distance < r + f.min_gap) {
          ok = false;
          break;
        }
      }
    }
    if (!ok) continue;
    buckets[static_cast<std::size_t>(cy) * static_cast<std::size_t>(bx) +
            static_cast<std::size_t>(cx)]
        .emplace_back(x, y, r);
    Primitive p;
    p.id = f.id_prefix + std::to_string(f.placed);
    p.shape = Cylinder{c, r, 0.0, h};
    p.color = f.color;
    try {
      world.add(std::move(p));
    } catch (const std::invalid_argument& e) {
      where.fail(e.what());
    }
    ++f.placed;
  }
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError("cannot read scenario file '" + path + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw ScenarioError("cannot read scenario file '" + path + "'");
  return ss.str();
}

}  // namespace

std::vector<std::string> scenarioTopLevelKeys() {
  return std::vector<std::string>(kTopLevel.begin(), kTopLevel.end());
}

std::string assetsDir() {
  if (const char* e = std::getenv("GPA_ASSETS_DIR"); e != nullptr && *e != '\0') return e;
#ifdef GPA_ASSETS_DIR
  return GPA_ASSETS_DIR;
#else
  return "assets";
#endif
}

std::vector<std::string> availableScenarios() {
  std::vector<std::string> names;
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::path(assetsDir()) / "scenarios";
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string file = entry.path().filename().string();
    const std::string suffix = ".json";
    if (file.size() <= suffix.size() ||
        file.compare(file.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    if (file.find(".schema.") != std::string::npos) continue;
    names.push_back(file.substr(0, file.size() - suffix.size()));
  }
  std::sort(names.begin(), names.end());
  return names;
}

namespace {

Scenario parseDocument(const json& doc, const std::string& source_name,
                       std::optional<std::uint32_t> seed_override) {
  const Field root(doc);
  if (!doc.is_object()) root.fail("the document must be an object");
  root.allowOnly(kTopLevel);
  Scenario s;
  s.source = source_name;
  s.name = root["name"].string();
  if (s.name.empty()) root["name"].fail("must not be empty");
  s.description = root.stringOr("description", s.description);

  const Field b = root["bounds"];
  b.allowOnly({"min", "max"});
  Aabb bounds;
  bounds.min = b["min"].vec<3>();
  bounds.max = b["max"].vec<3>();
  if (!((bounds.max - bounds.min).minCoeff() > 0.0)) b["max"].fail("must exceed min on every axis");
  s.world = World(bounds);

  bool floor = true;
  Eigen::Vector3f floor_color = defaultColor(PrimitiveKind::kFloor);
  if (const auto f = root.find("floor")) {
    f->allowOnly({"enabled", "color"});
    floor = f->booleanOr("enabled", true);
    if (f->has("color")) floor_color = color((*f)["color"]);
  }
  if (floor) s.world.addFloor(floor_color);

  const Field st = root["start"];
  st.allowOnly({"position", "yaw_deg"});
  s.start.position = st["position"].vec<3>();
  s.start.yaw = st.numberOr("yaw_deg", 0.0) * kDeg;
  if ((s.start.position - s.start.position.cwiseMax(bounds.min).cwiseMin(bounds.max)).norm() > 0.0)
    st["position"].fail("outside the bounds");

  if (const auto t = root.find("task")) {
    t->allowOnly({"desired_speed", "time_limit_s", "goal", "route", "ceiling"});
    s.task.desired_speed = t->positiveOr("desired_speed", s.task.desired_speed);
    s.task.time_limit_s = t->positiveOr("time_limit_s", s.task.time_limit_s);
    if (const auto g = t->find("goal")) {
      g->allowOnly({"position", "radius"});
      Goal goal;
      goal.position = (*g)["position"].vec<3>();
      goal.radius = g->positiveOr("radius", goal.radius);
      s.task.goal = goal;
    }
    if (const auto r = t->find("route")) {
      r->each([&](const Field& p) { s.task.route.push_back(p.vec<3>()); });
    }
    if (const auto c = t->find("ceiling")) {
      s.task.ceiling = c->positive();
      if (!(*s.task.ceiling > s.start.position.z())) c->fail("must lie above the start");
    }
  }

  if (const auto obs = root.find("obstacles")) {
    for (std::size_t i = 0, n = obs->size(); i < n; ++i) {
      const Field o = (*obs)[i];
      Primitive p = parseObstacle(o, i, bounds);
      if (s.world.find(p.id) >= 0) (o.has("id") ? o["id"] : o).fail("duplicate id '" + p.id + "'");
      try {
        s.world.add(std::move(p));
      } catch (const std::invalid_argument& e) {
        o.fail(e.what());
      }
    }
  }

  if (const auto gens = root.find("generators")) {
    for (std::size_t i = 0, n = gens->size(); i < n; ++i) {
      const Field g = (*gens)[i];
      const std::string kind = g["kind"].string();
      if (kind != "forest") g["kind"].fail("unknown generator kind '" + kind + "' (forest)");
      ForestGenerator f = parseForest(g);
      if (seed_override) f.seed = *seed_override + static_cast<std::uint32_t>(i);
      generateForest(f, s.world, s.start, g);
      s.generators.push_back(std::move(f));
    }
  }

  if (const auto c = root.find("course")) {
    c->each([&](const Field& e) {
      const std::string id = e.string();
      const int index = s.world.find(id);
      if (index < 0) e.fail("unknown obstacle id '" + id + "'");
      if (!s.world.primitive(index).isCourseElement())
        e.fail("'" + id + "' is a " + kindName(s.world.primitive(index).kind()) +
               ", not a ring or a gate");
      s.course.push_back(index);
    });
  }

  // The start must not lie inside an obstacle.
  for (int i = 0; i < s.world.size(); ++i) {
    if (s.world.primitive(i).kind() == PrimitiveKind::kFloor) continue;
    if (s.world.primitiveDistance(i, s.start.position).distance < 0.0)
      st["position"].fail("inside obstacle '" + s.world.primitive(i).id + "'");
  }
  return s;
}

}  // namespace

Scenario parseScenario(const std::string& json_text, const std::string& source_name,
                       std::optional<std::uint32_t> seed_override) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    throw ScenarioError(source_name + ": invalid JSON: " + e.what());
  }
  try {
    return parseDocument(doc, source_name, seed_override);
  } catch (const fields::FieldError& e) {
    throw ScenarioError(source_name + ": " + e.what());
  }
}

namespace {
bool isScenarioPath(const std::string& name_or_path) {
  return name_or_path.find('/') != std::string::npos ||
         (name_or_path.size() >= 5 &&
          name_or_path.compare(name_or_path.size() - 5, 5, ".json") == 0);
}
}  // namespace

std::filesystem::path scenarioFile(const std::string& name_or_path) {
  if (isScenarioPath(name_or_path)) return name_or_path;
  return std::filesystem::path(assetsDir()) / "scenarios" / (name_or_path + ".json");
}

Scenario loadScenario(const std::string& name_or_path, std::optional<std::uint32_t> seed_override) {
  if (isScenarioPath(name_or_path))
    return parseScenario(readFile(name_or_path), name_or_path, seed_override);
  const std::filesystem::path file = scenarioFile(name_or_path);
  std::error_code ec;
  if (name_or_path.empty() || !std::filesystem::is_regular_file(file, ec)) {
    std::string list;
    for (const std::string& n : availableScenarios()) list += (list.empty() ? "" : ", ") + n;
    throw ScenarioError(
        "unknown scenario '" + name_or_path + "' (available: " +
        (list.empty() ? "none in " + (std::filesystem::path(assetsDir()) / "scenarios").string()
                      : list) +
        ")");
  }
  return parseScenario(readFile(file.string()), name_or_path + ".json", seed_override);
}

}  // namespace gpa::sim
