// Scenarios: the simulator's world, the course to fly and the task, read from
// assets/scenarios/*.json (the format: assets/scenarios/scenario.schema.json, JSON Schema draft
// 2020-12). A scenario holds the world's bounds and floor, its primitives (cylinders,
// boxes, rings, gates; any may be flagged a surprise obstacle), seeded generators that add more
// primitives at load time (a forest of a given density), an ordered course of rings and gates to
// pass, the start pose and the task (default desired speed, time limit, optional goal and route).
// Every error names the file and the JSON field path ("forest.json: obstacles[3].radius: must be
// positive"); unknown fields are errors. nlohmann-json stays inside scenario.cpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "hardware/sim/world.hpp"

namespace gpa::sim {

class ScenarioError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct StartPose {
  Eigen::Vector3d position = Eigen::Vector3d(0.0, 0.0, 1.0);  // m, world
  double yaw = 0.0;                                           // rad about world z (file: yaw_deg)
};

struct Goal {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double radius = 1.0;  // m: reached within this distance
};

struct Task {
  double desired_speed = 1.5;   // m/s, the operator's default throttle speed
  double time_limit_s = 120.0;  // s
  std::optional<Goal> goal;     // reached after the course (if any); none: the course alone
  // Waypoints a (simulated) operator follows, in order; empty: the course elements' centres.
  std::vector<Eigen::Vector3d> route;
  // The flight ceiling (world z, m; a geofence altitude): the planner's virtual ceiling, so that
  // the drone keeps below it (the forest: 2.5 m over its 2 m trees, so through them, not over).
  // None: none.
  std::optional<double> ceiling;
};

// A polyline in xy no generated obstacle may come nearer than half_width (+ its own radius).
struct Corridor {
  std::vector<Eigen::Vector2d> points;
  double half_width = 1.0;  // m
};

// Forest of vertical cylinders standing on the floor, drawn by dart throwing in a fixed order from
// std::mt19937(seed): for each attempt x, y, radius, height, each uniform as the engine's output
// / 2^32 (the same on every standard library). An attempt is rejected if the cylinder comes within
// start_clear_radius of the start (xy), within the corridor, within min_gap of another generated
// cylinder (exact, in xy) or of a primitive already in the world (other than the floor; checked at
// points along the axis every 0.25 m). count = round(density * area) obstacles are placed, so the
// density over the whole area is the requested one; failing within max_attempts_per_obstacle *
// count attempts is an error.
struct ForestGenerator {
  std::uint32_t seed = 1;
  Eigen::Vector2d area_min = Eigen::Vector2d::Zero();  // m, xy region of the centres
  Eigen::Vector2d area_max = Eigen::Vector2d::Zero();
  double density = 0.1;                                // obstacles per m^2 of the area
  Eigen::Vector2d radius = Eigen::Vector2d(0.1, 0.2);  // m, [min, max]
  Eigen::Vector2d height = Eigen::Vector2d(2.0, 2.0);  // m, [min, max]; bases on the floor
  double min_gap = 0.6;                                // m, surface to surface in xy
  double start_clear_radius = 2.0;                     // m, around the start position (xy)
  std::optional<Corridor> corridor;
  Eigen::Vector3f color = Eigen::Vector3f(0.42f, 0.30f, 0.18f);
  std::string id_prefix = "tree";  // ids are <prefix><n>, n from 0
  int max_attempts_per_obstacle = 200;
  // Filled in at load time:
  int requested = 0;  // round(density * area)
  int placed = 0;
  int first_index = -1;  // index of the first generated primitive in the world
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;  // the file (or source name) it was parsed from
  World world;
  std::vector<int> course;  // world primitive indices of the rings and gates, in order
  StartPose start;
  Task task;
  std::vector<ForestGenerator> generators;  // as used (seeds after any override, counts)
};

// Parses one scenario. A seed override replaces generator k's seed by seed_override + k.
Scenario parseScenario(const std::string& json_text, const std::string& source_name,
                       std::optional<std::uint32_t> seed_override = std::nullopt);
// Loads a scenario by name (resolved as <assets>/scenarios/<name>.json) or by path (anything
// with a '/' or ending in ".json"). Unknown names throw ScenarioError listing the available
// ones; an unreadable file throws ScenarioError naming it.
Scenario loadScenario(const std::string& name_or_path,
                      std::optional<std::uint32_t> seed_override = std::nullopt);
// The file loadScenario reads for a name or path (it may not exist).
std::filesystem::path scenarioFile(const std::string& name_or_path);

// The assets directory: the environment variable GPA_ASSETS_DIR if set, else the compile
// definition GPA_ASSETS_DIR, else "assets".
std::string assetsDir();
// The names of the scenarios in <assets>/scenarios, sorted.
std::vector<std::string> availableScenarios();
// The top-level keys the parser accepts (for the schema check).
std::vector<std::string> scenarioTopLevelKeys();

}  // namespace gpa::sim
