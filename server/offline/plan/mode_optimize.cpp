#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "hardware/json/field_reader.hpp"
#include "planner/map/esdf.hpp"
#include "planner/map/grid_path_search.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/trajectory_optimizer.hpp"
#include "server/files/input_error.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/problem_modes.hpp"

namespace gpa::server::problem {
namespace {

using fields::Field;
using nlohmann::json;

traj::AnalyticDistanceField obstaclesFromJson(const Field& list) {
  traj::AnalyticDistanceField field;
  list.each([&](const Field& o) {
    o.object();
    const Field type = o["type"];
    const std::string t = type.string();
    if (t == "cylinder") {
      o.allowOnly({"type", "center", "radius", "z"});
      traj::VerticalCylinder c;
      c.center = o["center"].vec<2>();
      c.radius = o["radius"].positive();
      const Field zf = o["z"];
      const Eigen::Vector2d z = zf.vec<2>();
      if (!(z(1) > z(0))) zf.fail("expected [z0, z1] with z1 > z0");
      c.z_min = z(0);
      c.z_max = z(1);
      field.cylinders.push_back(c);
    } else if (t == "sphere") {
      o.allowOnly({"type", "center", "radius", "velocity"});
      traj::Sphere s;
      s.center = o["center"].vec<3>();
      s.radius = o["radius"].positive();
      if (const auto v = o.find("velocity")) s.velocity = v->vec<3>();
      field.spheres.push_back(s);
    } else if (t == "box") {
      o.allowOnly({"type", "min", "max"});
      traj::Box b;
      b.min = o["min"].vec<3>();
      b.max = o["max"].vec<3>();
      if (!(b.max.array() > b.min.array()).all()) o["max"].fail("must exceed min on every axis");
      field.boxes.push_back(b);
    } else {
      type.fail("unknown obstacle type '" + t + "' (cylinder, sphere, box)");
    }
  });
  return field;
}

// "map": the depth frames and/or a prior map file fused into the local grid around `center`, then
// the ESDF the optimiser plans on. Unknown space counts as free.
MapSummary buildMap(const std::optional<Field>& m, const Eigen::Vector3d& default_center,
                    const std::string& base_dir, map::LocalGridConfig grid_config,
                    map::Esdf& esdf) {
  if (m) {
    m->allowOnly({"depth_frames", "file", "grid", "center"});
    if (!m->has("depth_frames") && !m->has("file")) m->fail("expected depth_frames, file, or both");
    if (const auto g = m->find("grid")) applyGridConfig(*g, grid_config);
  }
  MapSummary summary;
  map::LocalOccupancyGrid& grid = summary.grid.emplace(grid_config);
  const std::optional<Field> center = m ? m->find("center") : std::nullopt;
  grid.moveTo(center ? Eigen::Vector3d(center->vec<3>()) : default_center);
  const auto t0 = std::chrono::steady_clock::now();
  auto integrate = [&](const DepthFrame& f, const std::string& where) {
    try {
      grid.integrate(f.depth, f.camera, f.pose);
    } catch (const std::invalid_argument& e) {
      throw InputError(where + ": " + e.what());
    }
    ++summary.depth_frames;
  };
  if (const auto file = m ? m->find("file") : std::nullopt)
    summary.prior_points = grid.markOccupied(readPriorMap(*file, base_dir));
  if (const auto frames = m ? m->find("depth_frames") : std::nullopt) {
    if (frames->size() == 0) frames->fail("expected at least one frame");
    frames->each([&](const Field& f) {
      f.object("{image, camera, pose}").allowOnly({"image", "camera", "pose"});
      DepthFrame frame;
      frame.camera = cameraFromJson(f["camera"]);
      frame.pose = poseFromJson(f["pose"]);
      frame.depth = readDepthImage(f["image"], frame.camera, base_dir);
      integrate(frame, f.path());
    });
  }
  const auto t1 = std::chrono::steady_clock::now();
  map::BinaryOccupancy occupancy;
  grid.extractOccupancy(occupancy);
  for (std::uint8_t o : occupancy.occupied) summary.occupied_voxels += o;
  esdf.compute(occupancy);
  const auto t2 = std::chrono::steady_clock::now();
  summary.fusion_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  summary.esdf_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  return summary;
}

// Solves `problem` and returns the optimize-mode result document.
json optimizeAndReport(const traj::OptimizationProblem& problem,
                       const traj::OptimizerConfig& config,
                       const std::optional<MapSummary>& map_summary, const map::Esdf& esdf,
                       const std::string& warm_start) {
  traj::TrajectoryOptimizer optimizer(config);
  const auto t0 = std::chrono::steady_clock::now();
  const traj::OptimizationResult r = optimizer.optimize(problem);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (r.status == traj::OptimizerStatus::kInvalidInput) throw InputError(r.message);
  return resultJson(problem, r, ms, map_summary, esdf, warm_start);
}

}  // namespace

json solveOptimize(const Field& in, traj::OptimizerConfig config, const std::string& base_dir) {
  in.allowOnly({"mode", "start", "target", "path", "desired_speed", "limits", "obstacles", "map",
                "visibility_target", "weights"});
  traj::OptimizationProblem problem;
  const Field start = in["start"];
  start.object("{p, v, a}").allowOnly({"p", "v", "a"});
  problem.start.col(0) = start["p"].vec<3>();
  const auto v = start.find("v");
  const auto a = start.find("a");
  problem.start.col(1) = v ? Eigen::Vector3d(v->vec<3>()) : Eigen::Vector3d::Zero();
  problem.start.col(2) = a ? Eigen::Vector3d(a->vec<3>()) : Eigen::Vector3d::Zero();
  problem.target = in["target"].vec<3>();
  if (const auto path = in.find("path")) {
    path->each([&](const Field& p) { problem.path.push_back(p.vec<3>()); });
  }
  problem.desired_speed = in["desired_speed"].positive();
  if (const auto l = in.find("limits")) applyLimits(*l, config.limits);
  if (const auto w = in.find("weights")) applyWeights(*w, config.weights);
  std::string warm_start = in.has("path") ? "given" : "straight";
  traj::AnalyticDistanceField field;
  map::Esdf esdf;
  std::optional<MapSummary> map_summary;
  if (in.has("obstacles") && in.has("map"))
    in.failAt("map", "give either obstacles or map, not both");
  if (const auto obstacles = in.find("obstacles")) field = obstaclesFromJson(*obstacles);
  problem.field = &field;
  if (const auto m = in.find("map")) {
    map::LocalGridConfig grid;
    grid.inflation_radius = config.drone_radius + config.safety_margin;
    map_summary = buildMap(m, 0.5 * (problem.start.col(0) + problem.target), base_dir, grid, esdf);
    problem.field = &esdf;
    // Without a given path, a straight warm start that crosses the inflated map is replaced by a
    // grid search around it (the depth camera sees only the front of an obstacle).
    if (problem.path.empty() &&
        !map::segmentFree(*map_summary->grid, problem.start.col(0), problem.target)) {
      const map::GridPathResult search =
          map::searchGridPath(*map_summary->grid, problem.start.col(0), problem.target);
      warm_start = std::string("grid_search_") + map::toString(search.status);
      if (search.status == map::GridPathStatus::kFound) {
        problem.path.assign(search.path.begin() + 1, search.path.end() - 1);
        warm_start = "grid_search";
      }
    }
  }
  if (const auto t = in.find("visibility_target")) problem.visibility_target = t->vec<3>();
  return optimizeAndReport(problem, config, map_summary, esdf, warm_start);
}

}  // namespace gpa::server::problem
