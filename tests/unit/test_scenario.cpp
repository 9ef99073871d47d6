// Scenario files: every shipped scenario loads and is flyable by a drone of radius 0.2 m (a
// polyline through every course element keeps 0.25 m of clearance and passes each in order; where
// the route crosses clutter, a grid search at flight height finds a way); the forest generator is
// deterministic for a seed, different for another, at the requested density and spacing; the start
// is clear; bad files give a message naming the file, the field and the problem; the schema file
// lists what the parser accepts.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <queue>
#include <random>
#include <set>

#include "hardware/sim/scenario.hpp"

using namespace gpa::sim;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kDroneRadius = 0.2;
const std::vector<std::string> kShipped = {"forest", "indoor", "maze", "outdoor", "racing"};

std::string errorOf(const std::string& text, const std::string& source = "bad.json") {
  try {
    parseScenario(text, source);
  } catch (const ScenarioError& e) {
    return e.what();
  }
  return "(no error)";
}

// A minimal valid scenario with `extra` spliced into the top-level object.
std::string minimal(const std::string& extra = "") {
  return R"({"name": "t", "bounds": {"min": [0, 0, 0], "max": [10, 10, 3]},
             "start": {"position": [1, 1, 1]})" +
         (extra.empty() ? std::string() : ", " + extra) + "}";
}

std::string withObstacle(const std::string& obstacle) {
  return minimal(R"("obstacles": [{"kind": "cylinder", "center": [5, 5], "radius": 0.3}, )" +
                 obstacle + "]");
}

// The polyline a pilot would fly: start, then 1 m before and after each course element along its
// normal (or the route), then the goal.
std::vector<Vector3d> flightLine(const Scenario& s, const Vector3d& from) {
  std::vector<Vector3d> line = {from};
  if (!s.course.empty()) {
    for (int i : s.course) {
      const Vector3d n = s.world.forwardNormal(i);
      const Aabb b = s.world.primitiveBounds(i);
      Vector3d c = 0.5 * (b.min + b.max);
      if (const auto* g = std::get_if<Gate>(&s.world.primitive(i).shape)) c = g->center;
      if (const auto* r = std::get_if<Ring>(&s.world.primitive(i).shape)) c = r->center;
      line.push_back(c - n);
      line.push_back(c + n);
    }
  } else {
    line.insert(line.end(), s.task.route.begin(), s.task.route.end());
  }
  if (s.task.goal) line.push_back(s.task.goal->position);
  return line;
}

// Is there a path at height z from a to b keeping `clearance` (grid search, 0.05 m cells)?
bool connected(const World& w, const Vector2d& a, const Vector2d& b, double z, double clearance,
               const Vector2d& lo, const Vector2d& hi) {
  const double h = 0.05;
  const int nx = static_cast<int>((hi.x() - lo.x()) / h),
            ny = static_cast<int>((hi.y() - lo.y()) / h);
  const auto index = [&](const Vector2d& p) {
    return std::make_pair(static_cast<int>((p.x() - lo.x()) / h),
                          static_cast<int>((p.y() - lo.y()) / h));
  };
  std::vector<signed char> state(static_cast<std::size_t>(nx) * ny,
                                 -1);  // -1 unknown, 0 blocked, 1 seen
  const auto free = [&](int i, int j) {
    signed char& s = state[static_cast<std::size_t>(j) * nx + i];
    if (s < 0)
      s = w.signedDistance(Vector3d(lo.x() + (i + 0.5) * h, lo.y() + (j + 0.5) * h, z)).distance >=
          clearance;
    return s == 1;
  };
  auto [ai, aj] = index(a);
  const auto [bi, bj] = index(b);
  if (!free(ai, aj) || !free(bi, bj)) return false;
  // Best first (nearest the goal first): finds a way without visiting the whole area.
  using Item = std::pair<double, std::pair<int, int>>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  std::vector<char> seen(state.size(), 0);
  const auto push = [&](int i, int j) { q.push({std::hypot(i - bi, j - bj), {i, j}}); };
  push(ai, aj);
  seen[static_cast<std::size_t>(aj) * nx + ai] = 1;
  while (!q.empty()) {
    const auto [i, j] = q.top().second;
    q.pop();
    if (i == bi && j == bj) return true;
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int k = 0; k < 4; ++k) {
      const int x = i + di[k], y = j + dj[k];
      if (x < 0 || y < 0 || x >= nx || y >= ny || seen[static_cast<std::size_t>(y) * nx + x])
        continue;
      seen[static_cast<std::size_t>(y) * nx + x] = 1;
      if (free(x, y)) push(x, y);
    }
  }
  return false;
}

}  // namespace

TEST(Scenario, EveryShippedScenarioLoads) {
  EXPECT_EQ(availableScenarios(), kShipped);
  for (const std::string& name : kShipped) {
    const Scenario s = loadScenario(name);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.description.empty());
    EXPECT_EQ(s.world.primitive(0).kind(), PrimitiveKind::kFloor);
    int surprise = 0, rings = 0, gates = 0, other = 0;
    for (const Primitive& p : s.world.primitives()) {
      surprise += p.surprise;
      rings += p.kind() == PrimitiveKind::kRing;
      gates += p.kind() == PrimitiveKind::kGate;
      other += p.kind() == PrimitiveKind::kCylinder || p.kind() == PrimitiveKind::kBox;
    }
    for (int i : s.course) EXPECT_TRUE(s.world.primitive(i).isCourseElement());
    const Vector3d ext = s.world.bounds().max - s.world.bounds().min;
    std::cout << name << ": " << s.world.size() << " primitives (" << other << " cylinders/boxes, "
              << rings << " rings, " << gates << " gates, " << surprise << " surprise), course of "
              << s.course.size() << ", bounds " << ext.transpose() << " m, speed "
              << s.task.desired_speed << " m/s, limit " << s.task.time_limit_s << " s\n";
  }
}

TEST(Scenario, ShippedScenariosMatchThePaper) {
  const Scenario racing = loadScenario("racing");
  EXPECT_GE(racing.course.size(), 8u);
  double zmin = 1e9, zmax = -1e9, pitch_max = 0.0;
  std::set<long> yaws;
  for (int i : racing.course) {
    const Ring& r = std::get<Ring>(racing.world.primitive(i).shape);
    EXPECT_NEAR(2 * r.inner_radius, 1.0, 1e-12);  // about 1 m openings
    zmin = std::min(zmin, r.center.z());
    zmax = std::max(zmax, r.center.z());
    pitch_max = std::max(pitch_max, std::abs(std::asin(r.normal.z())));
    yaws.insert(std::lround(std::atan2(r.normal.y(), r.normal.x()) * 10));
  }
  EXPECT_GE(zmax - zmin, 1.0);  // varied heights
  EXPECT_GE(pitch_max, 0.1);    // and angles
  EXPECT_EQ(yaws.size(), racing.course.size());

  const Scenario maze = loadScenario("maze");
  int surprises = 0;
  for (const Primitive& p : maze.world.primitives()) {
    surprises += p.surprise;
    if (p.kind() == PrimitiveKind::kBox && !p.surprise) {
      EXPECT_NEAR(std::get<Box>(p.shape).size.z(), 3.0, 1e-12);  // walls 3 m tall
    }
  }
  EXPECT_EQ(surprises, 3);
  ASSERT_EQ(maze.task.route.size(), 5u);  // start, three corners, goal
  // Each surprise obstacle is hidden from the route's first leg before its corner: from the
  // previous corner a ray at it meets a wall first.
  for (int k = 0; k < 3; ++k) {
    const int so = maze.world.find("so" + std::to_string(k + 1));
    const Aabb b = maze.world.primitiveBounds(so);
    const Vector3d target = 0.5 * (b.min + b.max);
    const Vector3d from = maze.task.route[static_cast<std::size_t>(k)] +
                          0.5 * (maze.task.route[static_cast<std::size_t>(k + 1)] -
                                 maze.task.route[static_cast<std::size_t>(k)]);
    const RayHit hit = maze.world.raycast(from, target - from, 100);
    ASSERT_TRUE(hit.hit);
    EXPECT_NE(hit.primitive, so) << "so" << k + 1 << " visible from " << from.transpose();
  }

  const Scenario forest = loadScenario("forest");
  ASSERT_EQ(forest.generators.size(), 1u);
  const ForestGenerator& f = forest.generators[0];
  EXPECT_EQ(Vector2d(f.area_max - f.area_min), Vector2d(60, 20));
  EXPECT_EQ(f.placed, 750);
  EXPECT_NEAR(forest.world.bounds().max.z() - forest.world.bounds().min.z(), 2.0, 1e-12);
  ASSERT_TRUE(forest.task.ceiling);  // through the 2 m trees, not over them
  EXPECT_EQ(*forest.task.ceiling, 2.5);
  EXPECT_FALSE(loadScenario("racing").task.ceiling);

  const Scenario indoor = loadScenario("indoor");
  std::vector<double> gate_widths, ring_openings;
  for (int i : indoor.course) {
    const Primitive& p = indoor.world.primitive(i);
    if (p.kind() == PrimitiveKind::kGate)
      gate_widths.push_back(std::get<Gate>(p.shape).inner_width);
    if (p.kind() == PrimitiveKind::kRing)
      ring_openings.push_back(2 * std::get<Ring>(p.shape).inner_radius);
  }
  EXPECT_EQ(gate_widths, std::vector<double>({2.0, 2.0}));
  EXPECT_EQ(ring_openings, std::vector<double>({1.0, 1.0, 0.8, 0.8}));
  // The pillar stretch: 11 m from the start, each pillar's nearest neighbour < 1.5 m away.
  std::vector<Vector2d> pillars;
  for (const Primitive& p : indoor.world.primitives())
    if (p.id.rfind("pillar", 0) == 0) pillars.push_back(std::get<Cylinder>(p.shape).center);
  ASSERT_GE(pillars.size(), 20u);
  for (const Vector2d& a : pillars) {
    double nearest = 1e9;
    for (const Vector2d& b : pillars)
      if ((a - b).norm() > 0) nearest = std::min(nearest, (a - b).norm());
    EXPECT_LT(nearest, 1.5);
    EXPECT_LT(a.x(), 11.0);
  }
  EXPECT_NEAR((indoor.task.route[1] - indoor.start.position).norm(), 11.0, 1e-12);

  const Scenario outdoor = loadScenario("outdoor");
  const Vector3d ext = outdoor.world.bounds().max - outdoor.world.bounds().min;
  EXPECT_EQ(Vector2d(ext.head<2>()), Vector2d(35, 35));
  int og = 0, orr = 0;
  for (int i : outdoor.course)
    (outdoor.world.primitive(i).kind() == PrimitiveKind::kGate ? og : orr)++;
  EXPECT_GE(og, 3);
  EXPECT_GE(orr, 3);
}

TEST(Scenario, ShippedScenariosAreFlyable) {
  for (const std::string& name : kShipped) {
    const Scenario s = loadScenario(name);
    // Indoors the clearance is checked from the end of the pillar stretch (searched below).
    const std::vector<Vector3d> line =
        flightLine(s, name == "indoor" ? s.task.route[1] : s.start.position);
    double worst = 1e9;
    Vector3d worst_at = Vector3d::Zero();
    std::size_t next = 0;  // next course element to pass
    Vector3d prev = line.front();
    for (std::size_t k = 1; k < line.size(); ++k) {
      const int n = std::max(1, static_cast<int>((line[k] - line[k - 1]).norm() / 0.02));
      for (int j = 1; j <= n; ++j) {
        const Vector3d p = line[k - 1] + (line[k] - line[k - 1]) * j / n;
        const double d = s.world.signedDistance(p).distance;
        if (d < worst) {
          worst = d;
          worst_at = p;
        }
        for (std::size_t e = 0; e < s.course.size(); ++e) {
          const Pass pass = s.world.passes(s.course[e], prev, p, kDroneRadius);
          if (pass.direction == 0 || pass.clearance < -1.0) continue;  // not near the element
          EXPECT_EQ(e, next) << name << ": crossed " << s.world.primitive(s.course[e]).id
                             << " out of order";
          EXPECT_TRUE(pass.through && pass.direction == 1)
              << name << ": " << s.world.primitive(s.course[e]).id;
          if (e == next) ++next;
        }
        prev = p;
      }
    }
    EXPECT_EQ(next, s.course.size()) << name;
    if (name == "forest" || name == "indoor") {
      // The straight route crosses the pillars: a way around them at flight height must exist.
      const Vector3d a = s.start.position;
      const Vector3d b = name == "forest" ? s.task.goal->position : s.task.route[1];
      const Aabb w = s.world.bounds();
      const auto t0 = std::chrono::steady_clock::now();
      EXPECT_TRUE(connected(s.world, a.head<2>(), b.head<2>(), 1.0, kDroneRadius + 0.05,
                            w.min.head<2>(), Vector2d(b.x() + 0.5, w.max.y())))
          << name;
      std::cout << name << ": way through the pillars at 0.25 m clearance found ("
                << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()
                << " s)\n";
    }
    if (name != "forest") {
      EXPECT_GE(worst, kDroneRadius + 0.05) << name << " at " << worst_at.transpose();
      std::cout << name << ": flight line's least clearance " << worst << " m\n";
    }
  }
}

TEST(Scenario, StartIsClearAndInsideTheBounds) {
  for (const std::string& name : kShipped) {
    const Scenario s = loadScenario(name);
    double clear = 1e9;
    for (int i = 0; i < s.world.size(); ++i)
      if (s.world.primitive(i).kind() != PrimitiveKind::kFloor)
        clear = std::min(clear, s.world.primitiveDistance(i, s.start.position).distance);
    EXPECT_GE(clear, 0.5) << name;
    EXPECT_GE(s.start.position.z(), 0.5) << name;
    std::cout << name << ": start " << clear << " m from the nearest obstacle\n";
  }
}

TEST(Scenario, ForestGeneratorIsSeededAtTheRequestedDensity) {
  const Scenario a = loadScenario("forest");
  const Scenario b = loadScenario("forest");
  const Scenario c = loadScenario("forest", 7u);
  ASSERT_EQ(a.world.size(), b.world.size());
  const ForestGenerator& f = a.generators[0];
  EXPECT_EQ(f.seed, 2022u);
  EXPECT_EQ(c.generators[0].seed, 7u);
  int same = 0;
  for (int i = 0; i < a.world.size(); ++i) {
    const auto* ca = std::get_if<Cylinder>(&a.world.primitive(i).shape);
    const auto* cb = std::get_if<Cylinder>(&b.world.primitive(i).shape);
    if (!ca) continue;
    ASSERT_TRUE(cb);
    EXPECT_EQ(ca->center, cb->center);
    EXPECT_EQ(ca->radius, cb->radius);
    if (i >= c.world.size()) continue;
    const auto* cc = std::get_if<Cylinder>(&c.world.primitive(i).shape);
    if (cc && cc->center == ca->center) ++same;
  }
  EXPECT_EQ(same, 0);
  // Density over the area, spacing, sizes and the clear start.
  const double area = (f.area_max - f.area_min).prod();
  std::vector<Cylinder> trees;
  for (int i = f.first_index; i < f.first_index + f.placed; ++i)
    trees.push_back(std::get<Cylinder>(a.world.primitive(i).shape));
  EXPECT_NEAR(trees.size() / area, 0.625, 0.625 * 0.01);
  double min_gap = 1e9;
  for (std::size_t i = 0; i < trees.size(); ++i) {
    const Cylinder& t = trees[i];
    EXPECT_TRUE((t.center.array() >= f.area_min.array()).all() &&
                (t.center.array() <= f.area_max.array()).all());
    EXPECT_GE(t.radius, f.radius(0));
    EXPECT_LE(t.radius, f.radius(1));
    EXPECT_EQ(t.z_min, 0.0);
    EXPECT_EQ(t.z_max, 2.0);
    EXPECT_GE((t.center - a.start.position.head<2>()).norm() - t.radius, f.start_clear_radius);
    for (std::size_t j = i + 1; j < trees.size(); ++j)
      min_gap = std::min(min_gap, (t.center - trees[j].center).norm() - t.radius - trees[j].radius);
  }
  EXPECT_GE(min_gap, f.min_gap);
  std::cout << "forest: " << trees.size() << " trees on " << area
            << " m^2 = " << trees.size() / area << " per m^2, least gap " << min_gap << " m\n";
  // The outdoor trees keep off the corridor and from the gates and rings.
  const Scenario o = loadScenario("outdoor");
  const ForestGenerator& g = o.generators[0];
  EXPECT_TRUE(g.corridor.has_value());
  for (int i = g.first_index; i < g.first_index + g.placed; ++i)
    for (int k = 1; k < g.first_index; ++k) {
      const Cylinder& t = std::get<Cylinder>(o.world.primitive(i).shape);
      // Checked along the axis every 0.25 m: between samples at most 0.125 m less.
      EXPECT_GE(o.world.primitiveDistance(k, Vector3d(t.center.x(), t.center.y(), 1.5)).distance,
                t.radius + g.min_gap - 0.125);
    }
}

TEST(Scenario, SeedOverrideGivesADifferentValidForest) {
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    const Scenario s = loadScenario("forest", seed);
    EXPECT_EQ(s.generators[0].placed, 750);
  }
  // A custom generator whose seed the file fixes, loaded through a path.
  const std::string path =
      (std::filesystem::temp_directory_path() / "gpa_test_scenario.json").string();
  std::ofstream(path) << minimal(
      R"("generators": [{"kind": "forest", "seed": 5, "area": {"min": [2, 2], "max": [8, 8]},
                                   "density": 0.2, "corridor": {"points": [[2, 5], [8, 5]], "half_width": 1.0}}])");
  const Scenario s = loadScenario(path);
  EXPECT_EQ(s.generators[0].placed, 7);  // round(0.2 * 36)
  for (int i = s.generators[0].first_index; i < s.world.size(); ++i) {
    const Cylinder& c = std::get<Cylinder>(s.world.primitive(i).shape);
    EXPECT_GE(std::abs(c.center.y() - 5.0) - c.radius, 1.0);
  }
  std::filesystem::remove(path);
}

TEST(Scenario, BadFilesNameTheProblem) {
  EXPECT_EQ(
      errorOf(
          R"({"bounds": {"min": [0, 0, 0], "max": [1, 1, 1]}, "start": {"position": [0, 0, 0]}})"),
      "bad.json: name: missing required field");
  EXPECT_EQ(
      errorOf(
          R"({"name": 3, "bounds": {"min": [0, 0, 0], "max": [1, 1, 1]}, "start": {"position": [0, 0, 0]}})"),
      "bad.json: name: expected a string, got 3");
  EXPECT_EQ(errorOf(minimal(R"("obstacles": [{"kind": "cylinder", "center": [5, 5], "radius": 0.3},
                                             {"kind": "cylinder", "center": [2, 2], "radius": 0.3},
                                             {"kind": "cylinder", "center": [3, 2], "radius": 0.3},
                                             {"kind": "cylinder", "center": [3, 3], "radius": -0.3}])"),
                    "forest.json"),
            "forest.json: obstacles[3].radius: must be positive, got -0.3");
  EXPECT_EQ(errorOf(withObstacle(R"({"kind": "cylinder", "center": [3, 3], "radius": "big"})")),
            "bad.json: obstacles[1].radius: expected a number, got \"big\"");
  EXPECT_EQ(errorOf(withObstacle(R"({"kind": "cylinder", "center": [3, 3, 1], "radius": 1})")),
            "bad.json: obstacles[1].center: expected an array of 2 numbers, got [3,3,1]");
  EXPECT_EQ(errorOf(withObstacle(
                R"({"kind": "cylinder", "center": [3, 3], "radius": 1, "colour": [1, 0, 0]})")),
            "bad.json: obstacles[1].colour: unknown field (id, kind, color, surprise, center, "
            "radius, z, size, "
            "yaw_deg, pitch_deg, normal, inner_radius, thickness, inner_width, inner_height, "
            "bar_thickness, "
            "bar_depth, posts)");
  EXPECT_EQ(errorOf(withObstacle(
                R"({"kind": "box", "center": [3, 3, 1], "size": [1, 1, 1], "radius": 1})")),
            "bad.json: obstacles[1].radius: unknown field for a box (id, kind, color, surprise, "
            "center, size, "
            "yaw_deg)");
  EXPECT_EQ(
      errorOf(withObstacle(R"({"kind": "cone", "center": [3, 3, 1]})")),
      "bad.json: obstacles[1].kind: unknown obstacle kind 'cone' (cylinder, box, ring, gate)");
  EXPECT_EQ(errorOf(withObstacle(R"({"center": [3, 3, 1]})")),
            "bad.json: obstacles[1].kind: missing required field");
  EXPECT_EQ(
      errorOf(withObstacle(
          R"({"kind": "ring", "center": [3, 3, 1], "inner_radius": 0.5, "normal": [1, 0, 0], "yaw_deg": 30})")),
      "bad.json: obstacles[1]: give either normal or yaw_deg/pitch_deg, not both");
  EXPECT_EQ(
      errorOf(withObstacle(
          R"({"kind": "ring", "center": [3, 3, 1], "inner_radius": 0.5, "normal": [0, 0, 0]})")),
      "bad.json: obstacles[1].normal: must not be zero");
  EXPECT_EQ(
      errorOf(withObstacle(
          R"({"kind": "gate", "center": [3, 3, 1], "inner_width": 2, "inner_height": 1, "posts": 1})")),
      "bad.json: obstacles[1].posts: expected true or false, got 1");
  EXPECT_EQ(errorOf(withObstacle(
                R"({"kind": "cylinder", "id": "cylinder0", "center": [3, 3], "radius": 1})")),
            "bad.json: obstacles[1].id: duplicate id 'cylinder0'");
  EXPECT_EQ(
      errorOf(withObstacle(R"({"kind": "cylinder", "center": [3, 3], "radius": 1, "z": [2, 1]})")),
      "bad.json: obstacles[1].z: max must exceed min");
  EXPECT_EQ(errorOf(withObstacle(
                R"({"kind": "cylinder", "center": [3, 3], "radius": 1, "color": [2, 0, 0]})")),
            "bad.json: obstacles[1].color: components must lie in [0, 1]");
  EXPECT_EQ(
      errorOf(minimal(R"("speed": 3)")),
      "bad.json: speed: unknown field ($schema, name, description, bounds, floor, start, task, "
      "obstacles, generators, course)");
  EXPECT_EQ(errorOf(minimal(R"("task": {"desired_speed": 0})")),
            "bad.json: task.desired_speed: must be positive, got 0");
  EXPECT_EQ(errorOf(minimal(R"("task": {"ceiling": 0.8})")),
            "bad.json: task.ceiling: must lie above the start");
  EXPECT_EQ(errorOf(minimal(R"("task": {"ceiling": -2})")),
            "bad.json: task.ceiling: must be positive, got -2");
  EXPECT_EQ(errorOf(minimal(R"("task": {"ceiling": "high"})")),
            "bad.json: task.ceiling: expected a number, got \"high\"");
  EXPECT_EQ(errorOf(minimal(R"("task": {"goal": {"position": [1, 2]}})")),
            "bad.json: task.goal.position: expected an array of 3 numbers, got [1,2]");
  EXPECT_EQ(errorOf(minimal(R"("course": ["nothing"])")),
            "bad.json: course[0]: unknown obstacle id 'nothing'");
  EXPECT_EQ(
      errorOf(minimal(
          R"("obstacles": [{"kind": "cylinder", "id": "c", "center": [5, 5], "radius": 0.3}], "course": ["c"])")),
      "bad.json: course[0]: 'c' is a cylinder, not a ring or a gate");
  EXPECT_EQ(
      errorOf(minimal(
          R"("obstacles": [{"kind": "cylinder", "id": "c", "center": [1, 1], "radius": 0.3}])")),
      "bad.json: start.position: inside obstacle 'c'");
  EXPECT_EQ(
      errorOf(
          R"({"name": "t", "bounds": {"min": [0, 0, 0], "max": [10, 10, 3]}, "start": {"position": [11, 1, 1]}})"),
      "bad.json: start.position: outside the bounds");
  EXPECT_EQ(
      errorOf(
          R"({"name": "t", "bounds": {"min": [0, 0, 0], "max": [0, 10, 3]}, "start": {"position": [0, 1, 1]}})"),
      "bad.json: bounds.max: must exceed min on every axis");
  EXPECT_EQ(errorOf(minimal(R"("generators": [{"kind": "meadow"}])")),
            "bad.json: generators[0].kind: unknown generator kind 'meadow' (forest)");
  EXPECT_EQ(
      errorOf(minimal(
          R"("generators": [{"kind": "forest", "seed": -1, "area": {"min": [0, 0], "max": [1, 1]}, "density": 1}])")),
      "bad.json: generators[0].seed: must not be negative, got -1");
  EXPECT_EQ(
      errorOf(minimal(
          R"("generators": [{"kind": "forest", "seed": 1, "area": {"min": [0, 0], "max": [1, 1]}}])")),
      "bad.json: generators[0].density: missing required field");
  const std::string crowded = errorOf(minimal(R"("generators": [{"kind": "forest", "seed": 1,
      "area": {"min": [0, 0], "max": [4, 4]}, "density": 5, "max_attempts_per_obstacle": 10}])"));
  EXPECT_EQ(crowded.rfind("bad.json: generators[0]: placed only ", 0), 0u) << crowded;
  EXPECT_NE(crowded.find(" of 80 obstacles in 800 attempts (lower density, min_gap or radius)"),
            std::string::npos)
      << crowded;
  EXPECT_EQ(
      errorOf(minimal(
          R"("generators": [{"kind": "forest", "seed": 1, "area": {"min": [0, 0], "max": [4, 4]},
                                "density": 0.5, "radius": [0.3, 0.1]}])")),
      "bad.json: generators[0].radius: max must not be below min");
  EXPECT_EQ(errorOf("{\"name\": \"t\",", "broken.json").rfind("broken.json: invalid JSON: ", 0),
            0u);
  EXPECT_EQ(errorOf("[1, 2]"), "bad.json: the document must be an object");
}

TEST(Scenario, UnknownNamesAndUnreadableFiles) {
  try {
    loadScenario("volcano");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()),
              "unknown scenario 'volcano' (available: forest, indoor, maze, outdoor, racing)");
  }
  try {
    loadScenario("/nonexistent/dir/x.json");
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()), "cannot read scenario file '/nonexistent/dir/x.json'");
  }
  // The environment variable overrides the compiled-in assets directory.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "gpa_test_assets";
  std::filesystem::create_directories(dir / "scenarios");
  std::ofstream(dir / "scenarios" / "tiny.json") << minimal();
  ASSERT_EQ(setenv("GPA_ASSETS_DIR", dir.c_str(), 1), 0);
  EXPECT_EQ(availableScenarios(), std::vector<std::string>({"tiny"}));
  EXPECT_EQ(loadScenario("tiny").name, "t");
  EXPECT_THROW(loadScenario("racing"), ScenarioError);
  unsetenv("GPA_ASSETS_DIR");
  std::filesystem::remove_all(dir);
  EXPECT_EQ(loadScenario("racing").name, "racing");
}

TEST(Scenario, SchemaListsWhatTheParserAccepts) {
  std::ifstream in(assetsDir() + "/scenarios/scenario.schema.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json schema = nlohmann::json::parse(in);
  EXPECT_EQ(schema.at("$schema"), "https://json-schema.org/draft/2020-12/schema");
  std::set<std::string> keys;
  for (const auto& [k, v] : schema.at("properties").items()) keys.insert(k);
  const std::vector<std::string> accepted = scenarioTopLevelKeys();
  EXPECT_EQ(keys, std::set<std::string>(accepted.begin(), accepted.end()));
  EXPECT_FALSE(schema.at("additionalProperties").get<bool>());
  // Each obstacle kind's properties: a file using every one of them (but one orientation) parses.
  const auto& defs = schema.at("$defs");
  for (const std::string kind : {"cylinder", "box", "ring", "gate"}) {
    std::set<std::string> props;
    for (const auto& [k, v] : defs.at(kind).at("properties").items()) props.insert(k);
    nlohmann::json o = {
        {"kind", kind}, {"id", "x"}, {"color", {0.5, 0.5, 0.5}}, {"surprise", true}};
    const std::map<std::string, nlohmann::json> sample = {
        {"center", kind == "cylinder" ? nlohmann::json({5, 5}) : nlohmann::json({5, 5, 1.5})},
        {"radius", 0.3},
        {"z", {0, 2}},
        {"size", {1, 1, 1}},
        {"yaw_deg", 10},
        {"pitch_deg", 5},
        {"inner_radius", 0.5},
        {"thickness", 0.1},
        {"inner_width", 1.0},
        {"inner_height", 1.0},
        {"bar_thickness", 0.1},
        {"bar_depth", 0.1},
        {"posts", true},
        {"normal", {1, 0, 0}}};
    for (const std::string& p : props) {
      if (o.contains(p) || p == "normal") continue;
      ASSERT_TRUE(sample.count(p)) << kind << "." << p;
      o[p] = sample.at(p);
    }
    nlohmann::json doc = nlohmann::json::parse(minimal());
    doc["obstacles"] = {o};
    EXPECT_NO_THROW(parseScenario(doc.dump(), kind)) << kind;
  }
}

TEST(Scenario, ForestQueryCost) {
  // Not a timed test (budgets belong in tests/bench): prints what a 640 x 480 depth frame and a
  // distance query cost in the densest shipped world.
  const Scenario s = loadScenario("forest");
  const Vector3d o = s.start.position + Vector3d(4, 0, 0);
#ifdef NDEBUG
  const int W = 640, H = 480, queries = 100000;  // a sixteenth in unoptimised builds
#else
  const int W = 160, H = 120, queries = 6250;
#endif
  const double f = W / 2.0;  // 90 degrees horizontal field of view, body x forward
  int hits = 0;
  auto t0 = std::chrono::steady_clock::now();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u)
      hits += s.world.raycast(o, Vector3d(f, -(u - W / 2 + 0.5), -(v - H / 2 + 0.5)), 10.0).hit;
  const double ray_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> x(0, 60), y(-10, 10), z(0.2, 1.8);
  double sum = 0.0;
  t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < queries; ++i)
    sum += s.world.signedDistance(Vector3d(x(rng), y(rng), z(rng))).distance;
  const double sdf_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << "forest (" << s.world.size() << " primitives): " << W << " x " << H << " rays in "
            << ray_s * 1e3 << " ms (" << ray_s * 1e9 / (W * H) << " ns per ray, " << hits
            << " hits); " << sdf_s * 1e6 / queries << " us per distance query (mean "
            << sum / queries << " m)\n";
  EXPECT_GT(hits, W * H / 2);
}
