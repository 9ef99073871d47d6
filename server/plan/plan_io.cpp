#include "server/plan/plan_io.hpp"

#include <chrono>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <vector>

#include "planner/intent/intent.hpp"
#include "planner/map/esdf.hpp"
#include "planner/map/grid_path_search.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/planner/planner.hpp"
#include "planner/traj/analytic_obstacles.hpp"
#include "planner/traj/minco.hpp"
#include "planner/traj/trajectory_optimizer.hpp"
#include "server/mapio/map_files.hpp"

namespace gpa::server {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& field, const std::string& what) {
  throw InputError(field + ": " + what);
}

void rejectUnknownKeys(const json& j, const std::string& where,
                       std::initializer_list<const char*> known) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) fail(where.empty() ? it.key() : where + "." + it.key(), "unknown field");
  }
}

const json& require(const json& j, const char* key, const std::string& where) {
  const std::string field = where.empty() ? key : where + "." + key;
  if (!j.is_object() || !j.contains(key)) fail(field, "missing");
  return j.at(key);
}

std::string joinField(const std::string& where, const char* key) {
  return where.empty() ? key : where + "." + key;
}

double number(const json& j, const std::string& field) {
  if (!j.is_number()) fail(field, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) fail(field, "not a finite number");
  return v;
}

double positive(const json& j, const std::string& field) {
  const double v = number(j, field);
  if (!(v > 0.0)) fail(field, "must be positive");
  return v;
}

double nonNegative(const json& j, const std::string& field) {
  const double v = number(j, field);
  if (v < 0.0) fail(field, "must not be negative");
  return v;
}

template <int N>
Eigen::Matrix<double, N, 1> vec(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != N) {
    fail(field, "expected an array of " + std::to_string(N) + " numbers");
  }
  Eigen::Matrix<double, N, 1> v;
  for (int i = 0; i < N; ++i)
    v(i) = number(j[static_cast<size_t>(i)], field + "[" + std::to_string(i) + "]");
  return v;
}

const json& array(const json& j, const std::string& field) {
  if (!j.is_array()) fail(field, "expected an array");
  return j;
}

// [p, v, a] as a 3x3 boundary state.
traj::BoundaryState stateFromArray(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3) fail(field, "expected [p, v, a], three 3-vectors");
  traj::BoundaryState s;
  for (int c = 0; c < 3; ++c)
    s.col(c) = vec<3>(j[static_cast<size_t>(c)], field + "[" + std::to_string(c) + "]");
  return s;
}

json piecesJson(const traj::Trajectory& trajectory) {
  json pieces = json::array();
  for (const traj::Piece& piece : trajectory.pieces()) {
    json rows = json::array();
    for (int axis = 0; axis < 3; ++axis) {
      json row = json::array();
      for (int k = 0; k < traj::kCoeffsPerPiece; ++k) row.push_back(piece.coeffs(k, axis));
      rows.push_back(row);
    }
    pieces.push_back({{"duration", piece.duration}, {"coefficients", rows}});
  }
  return pieces;
}

json solveMinco(const json& in) {
  rejectUnknownKeys(in, "", {"mode", "head", "tail", "waypoints", "durations"});
  const traj::BoundaryState head = stateFromArray(require(in, "head", ""), "head");
  const traj::BoundaryState tail = stateFromArray(require(in, "tail", ""), "tail");
  const json& wp = array(require(in, "waypoints", ""), "waypoints");
  const json& du = array(require(in, "durations", ""), "durations");
  if (du.size() != wp.size() + 1) {
    fail("durations", "expected " + std::to_string(wp.size() + 1) +
                          " durations (one more than waypoints), got " + std::to_string(du.size()));
  }
  const int M = static_cast<int>(du.size());
  Eigen::Matrix3Xd q(3, M - 1);
  Eigen::VectorXd T(M);
  for (int i = 0; i + 1 < M; ++i)
    q.col(i) = vec<3>(wp[static_cast<size_t>(i)], "waypoints[" + std::to_string(i) + "]");
  for (int i = 0; i < M; ++i)
    T(i) = positive(du[static_cast<size_t>(i)], "durations[" + std::to_string(i) + "]");
  traj::MincoS3 minco;
  minco.reset(head, tail, M);
  minco.setParameters(q, T);
  return {{"pieces", piecesJson(minco.trajectory())}, {"energy", minco.energy()}};
}

traj::AnalyticDistanceField obstaclesFromJson(const json& list) {
  traj::AnalyticDistanceField field;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "obstacles[" + std::to_string(i) + "]";
    const json& o = list[i];
    if (!o.is_object()) fail(where, "expected an object");
    const json& type = require(o, "type", where);
    if (!type.is_string()) fail(where + ".type", "expected a string");
    const std::string t = type.get<std::string>();
    if (t == "cylinder") {
      rejectUnknownKeys(o, where, {"type", "center", "radius", "z"});
      traj::VerticalCylinder c;
      c.center = vec<2>(require(o, "center", where), where + ".center");
      c.radius = positive(require(o, "radius", where), where + ".radius");
      const Eigen::Vector2d z = vec<2>(require(o, "z", where), where + ".z");
      if (!(z(1) > z(0))) fail(where + ".z", "expected [z0, z1] with z1 > z0");
      c.z_min = z(0);
      c.z_max = z(1);
      field.cylinders.push_back(c);
    } else if (t == "sphere") {
      rejectUnknownKeys(o, where, {"type", "center", "radius", "velocity"});
      traj::Sphere s;
      s.center = vec<3>(require(o, "center", where), where + ".center");
      s.radius = positive(require(o, "radius", where), where + ".radius");
      if (o.contains("velocity")) s.velocity = vec<3>(o["velocity"], where + ".velocity");
      field.spheres.push_back(s);
    } else if (t == "box") {
      rejectUnknownKeys(o, where, {"type", "min", "max"});
      traj::Box b;
      b.min = vec<3>(require(o, "min", where), where + ".min");
      b.max = vec<3>(require(o, "max", where), where + ".max");
      if (!(b.max.array() > b.min.array()).all())
        fail(where + ".max", "must exceed min on every axis");
      field.boxes.push_back(b);
    } else {
      fail(where + ".type", "unknown obstacle type '" + t + "' (cylinder, sphere, box)");
    }
  }
  return field;
}

// A file named in the problem: absolute, or relative to the problem file's folder.
std::string resolvePath(const std::string& path, const std::string& base_dir) {
  if (path.empty() || path[0] == '/' || base_dir.empty()) return path;
  return base_dir + "/" + path;
}

std::string stringField(const json& j, const std::string& field) {
  if (!j.is_string() || j.get<std::string>().empty()) fail(field, "expected a non-empty string");
  return j.get<std::string>();
}

geometry::Pose poseFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) fail(where, "expected an object {p, q}");
  rejectUnknownKeys(j, where, {"p", "q"});
  geometry::Pose pose;
  pose.position = vec<3>(require(j, "p", where), where + ".p");
  const Eigen::Vector4d q = vec<4>(require(j, "q", where), where + ".q");
  if (std::abs(q.norm() - 1.0) > 1e-3) fail(where + ".q", "not a unit quaternion [w, x, y, z]");
  pose.orientation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
  return pose;
}

// T_body_camera: a 4 x 4 rigid transform, given as four rows.
Eigen::Isometry3d rigidFromJson(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 4)
    fail(where, "expected a 4 x 4 matrix (four rows of four numbers)");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    m.row(r) = vec<4>(j[static_cast<size_t>(r)], where + "[" + std::to_string(r) + "]").transpose();
  const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>();
  if (!(rot.transpose() * rot).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      std::abs(rot.determinant() - 1.0) > 1e-6 ||
      !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
    fail(where,
         "not a rigid transform (rotation must be orthonormal with determinant 1, last row [0, 0, "
         "0, 1])");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rot;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

geometry::CameraModel cameraFromJson(const json& j, const std::string& where) {
  if (!j.is_object()) fail(where, "expected an object");
  rejectUnknownKeys(j, where, {"width", "height", "fx", "fy", "cx", "cy", "T_body_camera"});
  geometry::CameraModel cam;
  auto dim = [&](const char* key) {
    const json& v = require(j, key, where);
    if (!v.is_number_integer() || v.get<long long>() < 1 || v.get<long long>() > 16384) {
      fail(joinField(where, key), "expected an integer in [1, 16384]");
    }
    return v.get<int>();
  };
  cam.intrinsics.width = dim("width");
  cam.intrinsics.height = dim("height");
  cam.intrinsics.fx = positive(require(j, "fx", where), joinField(where, "fx"));
  cam.intrinsics.fy = positive(require(j, "fy", where), joinField(where, "fy"));
  cam.intrinsics.cx = number(require(j, "cx", where), joinField(where, "cx"));
  cam.intrinsics.cy = number(require(j, "cy", where), joinField(where, "cy"));
  if (j.contains("T_body_camera"))
    cam.body_from_camera = rigidFromJson(j["T_body_camera"], where + ".T_body_camera");
  return cam;
}

void applyGridConfig(const json& g, map::LocalGridConfig& c, const std::string& where) {
  if (!g.is_object()) fail(where, "expected an object");
  rejectUnknownKeys(g, where,
                    {"size", "resolution", "min_range", "max_range", "pixel_skip",
                     "occupied_threshold", "virtual_floor", "virtual_ceiling"});
  if (g.contains("size")) {
    c.size = vec<3>(g["size"], where + ".size");
    if (!(c.size.array() > 0.0).all()) fail(where + ".size", "every edge must be positive");
  }
  if (g.contains("resolution")) c.resolution = positive(g["resolution"], where + ".resolution");
  if (g.contains("min_range")) c.min_range = nonNegative(g["min_range"], where + ".min_range");
  if (g.contains("max_range")) c.max_range = positive(g["max_range"], where + ".max_range");
  if (g.contains("pixel_skip")) {
    if (!g["pixel_skip"].is_number_integer() || g["pixel_skip"].get<long long>() < 1 ||
        g["pixel_skip"].get<long long>() > 64) {
      fail(where + ".pixel_skip", "expected an integer in [1, 64]");
    }
    c.pixel_skip = g["pixel_skip"].get<int>();
  }
  if (g.contains("occupied_threshold"))
    c.occupied_threshold = positive(g["occupied_threshold"], where + ".occupied_threshold");
  if (g.contains("virtual_floor"))
    c.virtual_floor = number(g["virtual_floor"], where + ".virtual_floor");
  if (g.contains("virtual_ceiling"))
    c.virtual_ceiling = number(g["virtual_ceiling"], where + ".virtual_ceiling");
  if (const std::string e = map::validate(c); !e.empty()) fail(where, e);
}

struct MapSummary {
  std::optional<map::LocalOccupancyGrid> grid;
  int depth_frames = 0;
  std::size_t prior_points = 0;
  std::size_t occupied_voxels = 0;
  double fusion_ms = 0.0;
  double esdf_ms = 0.0;
};

// One depth frame: the image (read against the camera's size), the camera and the body pose.
struct DepthFrame {
  geometry::DepthImage depth;
  geometry::CameraModel camera;
  geometry::Pose pose;
};

geometry::DepthImage readDepthImage(const json& image, const geometry::CameraModel& camera,
                                    const std::string& where, const std::string& base_dir) {
  const std::string path = resolvePath(stringField(image, where), base_dir);
  try {
    return readDepthPng(path, camera.intrinsics.width, camera.intrinsics.height);
  } catch (const InputError& e) {
    throw InputError(where + ": " + e.what());
  }
}

// "map.file": the prior map's occupied points (a .pcd cloud or a .bt octree), errors prefixed
// with the field.
std::vector<Eigen::Vector3f> readPriorMap(const json& m, const std::string& base_dir) {
  const std::string path = resolvePath(stringField(m["file"], "map.file"), base_dir);
  auto endsWith = [&](const std::string& e) {
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  try {
    if (endsWith(".pcd")) return readPointCloudPcd(path);
    if (endsWith(".bt")) return readOctreeBt(path).occupiedVoxelCenters();
    fail("map.file", "'" + path + "': expected a .pcd or .bt file");
  } catch (const InputError& e) {
    const std::string what = e.what();
    throw InputError(what.rfind("map.file", 0) == 0 ? what : "map.file: " + what);
  }
}

// "map": the depth frames and/or a prior map file fused into the local grid around `center`, then
// the ESDF the optimiser plans on. Unknown space counts as free.
MapSummary buildMap(const json* m, const Eigen::Vector3d& default_center,
                    const std::string& base_dir, map::LocalGridConfig grid_config,
                    map::Esdf& esdf) {
  if (m) {
    if (!m->is_object()) fail("map", "expected an object");
    rejectUnknownKeys(*m, "map", {"depth_frames", "file", "grid", "center"});
    if (!m->contains("depth_frames") && !m->contains("file")) {
      fail("map", "expected depth_frames, file, or both");
    }
    if (m->contains("grid")) applyGridConfig((*m)["grid"], grid_config, "map.grid");
  }
  MapSummary summary;
  map::LocalOccupancyGrid& grid = summary.grid.emplace(grid_config);
  grid.moveTo(m && m->contains("center") ? Eigen::Vector3d(vec<3>((*m)["center"], "map.center"))
                                         : default_center);
  const auto t0 = std::chrono::steady_clock::now();
  auto integrate = [&](const DepthFrame& f, const std::string& where) {
    try {
      grid.integrate(f.depth, f.camera, f.pose);
    } catch (const std::invalid_argument& e) {
      throw InputError(where + ": " + e.what());
    }
    ++summary.depth_frames;
  };
  if (m && m->contains("file"))
    summary.prior_points = grid.markOccupied(readPriorMap(*m, base_dir));
  if (m && m->contains("depth_frames")) {
    const json& frames = array((*m)["depth_frames"], "map.depth_frames");
    if (frames.empty()) fail("map.depth_frames", "expected at least one frame");
    for (size_t i = 0; i < frames.size(); ++i) {
      const std::string where = "map.depth_frames[" + std::to_string(i) + "]";
      const json& f = frames[i];
      if (!f.is_object()) fail(where, "expected an object {image, camera, pose}");
      rejectUnknownKeys(f, where, {"image", "camera", "pose"});
      DepthFrame frame;
      frame.camera = cameraFromJson(require(f, "camera", where), where + ".camera");
      frame.pose = poseFromJson(require(f, "pose", where), where + ".pose");
      frame.depth =
          readDepthImage(require(f, "image", where), frame.camera, where + ".image", base_dir);
      integrate(frame, where);
    }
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

void applyWeights(const json& w, traj::PenaltyWeights& weights, const std::string& where) {
  if (!w.is_object()) fail(where, "expected an object");
  rejectUnknownKeys(
      w, where,
      {"energy", "time", "feasibility", "collision", "visibility", "uniformity", "speed"});
  auto set = [&](const char* key, double& target) {
    if (w.contains(key)) target = nonNegative(w[key], joinField(where, key));
  };
  set("energy", weights.energy);
  set("time", weights.time);
  set("feasibility", weights.feasibility);
  set("collision", weights.collision);
  set("visibility", weights.visibility);
  set("uniformity", weights.uniformity);
  set("speed", weights.speed);
}

void applyLimits(const json& l, traj::DynamicLimits& limits, const std::string& where) {
  if (!l.is_object()) fail(where, "expected an object");
  rejectUnknownKeys(l, where, {"v", "a", "j"});
  if (l.contains("v")) limits.v = positive(l["v"], joinField(where, "v"));
  if (l.contains("a")) limits.a = positive(l["a"], joinField(where, "a"));
  if (l.contains("j")) limits.j = positive(l["j"], joinField(where, "j"));
}

json costJson(const traj::CostBreakdown& c) {
  return {{"energy", c.energy},
          {"time", c.time},
          {"feasibility", c.feasibility},
          {"collision", c.collision},
          {"visibility", c.visibility},
          {"uniformity", c.uniformity},
          {"speed", c.speed},
          {"total", c.total()}};
}

json arr3(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json polylineJson(const std::vector<Eigen::Vector3d>& points) {
  json out = json::array();
  for (const Eigen::Vector3d& p : points) out.push_back(arr3(p));
  return out;
}

// The optimize-mode result document for a finished solve.
json resultJson(const traj::OptimizationProblem& problem, const traj::OptimizationResult& r,
                double ms, const std::optional<MapSummary>& map_summary, const map::Esdf& esdf,
                const std::string& warm_start) {
  json out;
  out["status"] = traj::toString(r.status);
  if (!r.message.empty()) out["message"] = r.message;
  out["pieces"] = piecesJson(r.trajectory);
  out["duration"] = r.trajectory.duration();
  out["cost"] = costJson(r.cost);
  out["iterations"] = r.iterations;
  out["evaluations"] = r.evaluations;
  out["restarts"] = r.restarts;
  out["solve_ms"] = ms;
  out["limits"] = {{"v", r.limits.v}, {"a", r.limits.a}, {"j", r.limits.j}};
  out["check"] = {{"min_clearance", r.check.min_clearance},
                  {"max_v", r.check.max_v},
                  {"max_a", r.check.max_a},
                  {"max_j", r.check.max_j},
                  {"collision_free", r.check.collision_free},
                  {"within_limits", r.check.within_limits}};
  if (map_summary) {
    const map::VoxelBox& box = esdf.box();
    auto inside = [&](const Eigen::Vector3d& p) {
      return (p.array() >= box.minCorner().array()).all() &&
             (p.array() <= box.maxCorner().array()).all();
    };
    out["map"] = {
        {"depth_frames", map_summary->depth_frames},
        {"prior_points", map_summary->prior_points},
        {"occupied_voxels", map_summary->occupied_voxels},
        {"window", {{"min", arr3(box.minCorner())}, {"max", arr3(box.maxCorner())}}},
        {"covers_start_and_target", inside(problem.start.col(0)) && inside(problem.target)},
        {"warm_start", warm_start},
        {"warm_start_path", polylineJson(problem.path)},
        {"fusion_ms", map_summary->fusion_ms},
        {"esdf_ms", map_summary->esdf_ms}};
  }
  return out;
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

json solveOptimize(const json& in, traj::OptimizerConfig config, const std::string& base_dir) {
  rejectUnknownKeys(in, "",
                    {"mode", "start", "target", "path", "desired_speed", "limits", "obstacles",
                     "map", "visibility_target", "weights"});
  traj::OptimizationProblem problem;
  const json& start = require(in, "start", "");
  if (!start.is_object()) fail("start", "expected an object {p, v, a}");
  rejectUnknownKeys(start, "start", {"p", "v", "a"});
  problem.start.col(0) = vec<3>(require(start, "p", "start"), "start.p");
  problem.start.col(1) =
      start.contains("v") ? vec<3>(start["v"], "start.v") : Eigen::Vector3d::Zero();
  problem.start.col(2) =
      start.contains("a") ? vec<3>(start["a"], "start.a") : Eigen::Vector3d::Zero();
  problem.target = vec<3>(require(in, "target", ""), "target");
  if (in.contains("path")) {
    const json& path = array(in["path"], "path");
    for (size_t i = 0; i < path.size(); ++i)
      problem.path.push_back(vec<3>(path[i], "path[" + std::to_string(i) + "]"));
  }
  problem.desired_speed = positive(require(in, "desired_speed", ""), "desired_speed");
  if (in.contains("limits")) applyLimits(in["limits"], config.limits, "limits");
  if (in.contains("weights")) applyWeights(in["weights"], config.weights, "weights");
  std::string warm_start = in.contains("path") ? "given" : "straight";
  traj::AnalyticDistanceField field;
  map::Esdf esdf;
  std::optional<MapSummary> map_summary;
  if (in.contains("obstacles") && in.contains("map"))
    fail("map", "give either obstacles or map, not both");
  if (in.contains("obstacles")) field = obstaclesFromJson(array(in["obstacles"], "obstacles"));
  problem.field = &field;
  if (in.contains("map")) {
    map::LocalGridConfig grid;
    grid.inflation_radius = config.drone_radius + config.safety_margin;
    map_summary =
        buildMap(&in["map"], 0.5 * (problem.start.col(0) + problem.target), base_dir, grid, esdf);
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
  if (in.contains("visibility_target"))
    problem.visibility_target = vec<3>(in["visibility_target"], "visibility_target");
  return optimizeAndReport(problem, config, map_summary, esdf, warm_start);
}

// ---- intent and replan modes ---------------------------------------------------------------

int integerIn(const json& v, const std::string& field, int lo, int hi) {
  if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi) {
    fail(field, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v.get<int>();
}

// "intent": the intent tunables, every key optional (defaults: planner/intent/*.hpp).
intent::IntentConfig intentConfigFromJson(const json& j, intent::IntentConfig c) {
  const std::string w = "intent";
  if (!j.is_object()) fail(w, "expected an object");
  rejectUnknownKeys(j, w, {"perception_range", "filter", "topology", "target", "throttle", "rc"});
  auto object = [&](const char* key, std::initializer_list<const char*> known) -> const json* {
    if (!j.contains(key)) return nullptr;
    const json& o = j[key];
    if (!o.is_object()) fail(w + "." + key, "expected an object");
    rejectUnknownKeys(o, w + "." + key, known);
    return &o;
  };
  auto set = [&](const json* o, const char* part, const char* key, double& target,
                 bool allow_zero) {
    if (!o || !o->contains(key)) return;
    const std::string field = w + "." + part + "." + key;
    target = allow_zero ? nonNegative((*o)[key], field) : positive((*o)[key], field);
  };
  if (j.contains("perception_range")) {
    const Eigen::Vector2d r = vec<2>(j["perception_range"], w + ".perception_range");
    if (!(r(0) >= 0.0 && r(1) > r(0)))
      fail(w + ".perception_range", "expected [min, max] with 0 <= min < max");
    c.setPerceptionRange(r(0), r(1));
  }
  if (const json* f = object("filter", {"window", "min_confidence", "fixation_radius_px",
                                        "shift_min_samples", "shift_min_duration", "max_age"})) {
    if (f->contains("window"))
      c.filter.window = integerIn((*f)["window"], w + ".filter.window", 2, 1000);
    if (f->contains("shift_min_samples")) {
      c.filter.shift_min_samples =
          integerIn((*f)["shift_min_samples"], w + ".filter.shift_min_samples", 1, 1000);
    }
    set(f, "filter", "min_confidence", c.filter.min_confidence, true);
    set(f, "filter", "fixation_radius_px", c.filter.fixation_radius_px, false);
    set(f, "filter", "shift_min_duration", c.filter.shift_min_duration, true);
    set(f, "filter", "max_age", c.filter.max_age, false);
  }
  if (const json* t = object("topology", {"pixel_stride", "eps", "min_points", "min_cluster_area",
                                          "ground_height", "min_waypoint_spacing"})) {
    if (t->contains("pixel_stride"))
      c.topology.pixel_stride =
          integerIn((*t)["pixel_stride"], w + ".topology.pixel_stride", 1, 16);
    if (t->contains("min_points"))
      c.topology.min_points = integerIn((*t)["min_points"], w + ".topology.min_points", 1, 9);
    set(t, "topology", "eps", c.topology.eps, false);
    set(t, "topology", "min_cluster_area", c.topology.min_cluster_area, true);
    set(t, "topology", "min_waypoint_spacing", c.topology.min_waypoint_spacing, false);
    if (t->contains("ground_height")) {
      const json& g = (*t)["ground_height"];
      if (g.is_null()) {
        c.topology.ground_height.reset();
      } else {
        c.topology.ground_height = number(g, w + ".topology.ground_height");
      }
    }
  }
  if (const json* t = object("target", {"standoff", "min_range", "clearance"})) {
    set(t, "target", "standoff", c.target.standoff, true);
    set(t, "target", "min_range", c.target.min_range, true);
    set(t, "target", "clearance", c.target.clearance, true);
  }
  if (const json* t = object("throttle", {"max_speed", "deadzone"})) {
    set(t, "throttle", "max_speed", c.throttle.max_speed, false);
    set(t, "throttle", "deadzone", c.throttle.deadzone, true);
  }
  if (const json* r = object("rc", {"deadzone"})) set(r, "rc", "deadzone", c.rc.deadzone, true);
  if (const std::string e = intent::validate(c); !e.empty()) throw InputError(w + "." + e);
  return c;
}

struct IntentInput {
  DepthFrame frame;           // the depth image, its camera and the body pose
  geometry::CameraModel fpv;  // the camera the operator looks at
  std::vector<intent::GazeSample> gaze;
  std::optional<intent::RcSticks> rc;            // the RC-only baseline instead of gaze
  std::optional<intent::FilteredGaze> fixation;  // or the filter's output itself (a snapshot)
  double time = 0.0;                             // when the intent is taken
  intent::IntentConfig config;
};

IntentInput parseIntentInput(const json& in, const std::string& base_dir) {
  IntentInput r;
  if (in.contains("intent")) r.config = intentConfigFromJson(in["intent"], r.config);
  const json& depth = require(in, "depth", "");
  if (!depth.is_object()) fail("depth", "expected an object {image, camera}");
  rejectUnknownKeys(depth, "depth", {"image", "camera"});
  r.frame.camera = cameraFromJson(require(depth, "camera", "depth"), "depth.camera");
  r.frame.pose = poseFromJson(require(in, "pose", ""), "pose");
  r.fpv = r.frame.camera;
  if (in.contains("fpv")) {
    const json& fpv = in["fpv"];
    if (!fpv.is_object()) fail("fpv", "expected an object {camera}");
    rejectUnknownKeys(fpv, "fpv", {"camera"});
    r.fpv = cameraFromJson(require(fpv, "camera", "fpv"), "fpv.camera");
  }
  if (static_cast<int>(in.contains("gaze")) + static_cast<int>(in.contains("rc")) +
          static_cast<int>(in.contains("fixation")) !=
      1) {
    fail("gaze", "give one of gaze (samples), fixation (the filtered gaze) or rc (sticks)");
  }
  if (in.contains("fixation")) {
    const json& f = in["fixation"];
    if (!f.is_object()) fail("fixation", "expected an object {u, v, t, state, support}");
    rejectUnknownKeys(f, "fixation", {"u", "v", "t", "state", "support"});
    intent::FilteredGaze g;
    g.pixel = Eigen::Vector2d(number(require(f, "u", "fixation"), "fixation.u"),
                              number(require(f, "v", "fixation"), "fixation.v"));
    g.t = number(require(f, "t", "fixation"), "fixation.t");
    const std::string state = stringField(require(f, "state", "fixation"), "fixation.state");
    if (state == "fixating")
      g.state = intent::GazeState::kFixating;
    else if (state == "shifting")
      g.state = intent::GazeState::kShifting;
    else if (state == "lost")
      g.state = intent::GazeState::kLost;
    else
      fail("fixation.state", "expected \"fixating\", \"shifting\" or \"lost\"");
    const json& support = require(f, "support", "fixation");
    if (!support.is_number_integer() || support.get<long long>() < 0 ||
        support.get<long long>() > 1000000) {
      fail("fixation.support", "expected a whole number >= 0");
    }
    g.support = support.get<int>();
    r.fixation = g;
    r.time = g.t;
  } else if (in.contains("gaze")) {
    const json& g = array(in["gaze"], "gaze");
    if (g.empty()) fail("gaze", "expected at least one sample");
    for (size_t i = 0; i < g.size(); ++i) {
      const std::string where = "gaze[" + std::to_string(i) + "]";
      const json& e = g[i];
      if (!e.is_object()) fail(where, "expected an object {t, u, v, confidence}");
      rejectUnknownKeys(e, where, {"t", "u", "v", "confidence"});
      intent::GazeSample sample;
      sample.t = number(require(e, "t", where), where + ".t");
      // u, v null: the tracker lost the pupil (a blink); the filter rejects it.
      const json& u = require(e, "u", where);
      const json& v = require(e, "v", where);
      sample.pixel.x() =
          u.is_null() ? std::numeric_limits<double>::quiet_NaN() : number(u, where + ".u");
      sample.pixel.y() =
          v.is_null() ? std::numeric_limits<double>::quiet_NaN() : number(v, where + ".v");
      sample.confidence =
          e.contains("confidence") ? nonNegative(e["confidence"], where + ".confidence") : 1.0;
      if (sample.confidence > 1.0) fail(where + ".confidence", "expected a number in [0, 1]");
      if (!r.gaze.empty() && sample.t < r.gaze.back().t)
        fail(where + ".t", "samples must come oldest first");
      r.gaze.push_back(sample);
    }
    r.time = r.gaze.back().t;
  } else {
    const json& rc = in["rc"];
    if (!rc.is_object()) fail("rc", "expected an object {roll, pitch, climb}");
    rejectUnknownKeys(rc, "rc", {"roll", "pitch", "climb"});
    intent::RcSticks sticks;
    auto stick = [&](const char* key, double& target) {
      if (!rc.contains(key)) return;
      target = number(rc[key], std::string("rc.") + key);
      if (target < -1.0 || target > 1.0)
        fail(std::string("rc.") + key, "expected a deflection in [-1, 1]");
    };
    stick("roll", sticks.roll);
    stick("pitch", sticks.pitch);
    stick("climb", sticks.climb);
    r.rc = sticks;
  }
  if (in.contains("time")) r.time = number(in["time"], "time");
  r.frame.depth =
      readDepthImage(require(depth, "image", "depth"), r.frame.camera, "depth.image", base_dir);
  return r;
}

// The gaze filter over the input's samples, at the input's time.
struct FilterRun {
  intent::FilteredGaze gaze;
  std::size_t accepted = 0, blinks = 0;
};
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

// The intent-mode report of an intent.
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
    out["target_range"] = i.target.range;
    out["target_moved"] = i.target.moved;
    out["target_clear"] = i.target.clear;
    out["path"] = polylineJson(i.path.path);
  }
  out["intent_ms"] = ms;
  return out;
}

json solveIntent(const json& in, const std::string& base_dir) {
  rejectUnknownKeys(in, "", {"mode", "depth", "fpv", "pose", "gaze", "rc", "time", "intent"});
  const IntentInput input = parseIntentInput(in, base_dir);
  intent::IntentEstimator estimator(input.config);
  std::optional<FilterRun> filtered;
  intent::Intent i;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    if (input.rc) {
      i = estimator.fromRc(*input.rc, input.frame.camera, input.frame.pose, input.frame.depth);
    } else {
      filtered = filterGaze(input);
      i = estimator.fromGaze(filtered->gaze, input.fpv, input.frame.camera, input.frame.pose,
                             input.frame.depth);
    }
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("depth: ") + e.what());
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return intentReport(input, filtered, i, ms);
}

// One replan (the server's snapshot format), through the same planner facade the runtime uses:
// the depth image (and the map's extra frames or prior file) fused into the local grid, the
// intent, then the optimiser at the throttle's speed.
json solveReplan(const json& in, traj::OptimizerConfig config, const std::string& base_dir) {
  rejectUnknownKeys(
      in, "",
      {"mode", "depth", "fpv", "pose", "gaze", "fixation", "rc", "time", "intent", "throttle",
       "position", "velocity", "acceleration", "map", "optimizer", "limits", "weights"});
  if (in.contains("optimizer")) {  // (settings first: they fail before any file is read)
    try {
      config = parseOptimizerConfig(in["optimizer"].dump(), config);
    } catch (const InputError& e) {
      throw InputError(std::string("optimizer.") + e.what());
    }
  }
  const IntentInput input = parseIntentInput(in, base_dir);
  const double throttle = number(require(in, "throttle", ""), "throttle");
  if (throttle < 0.0 || throttle > 1.0) fail("throttle", "expected a number in [0, 1]");
  if (in.contains("limits")) applyLimits(in["limits"], config.limits, "limits");
  if (in.contains("weights")) applyWeights(in["weights"], config.weights, "weights");
  planner::PlannerConfig pc;
  pc.intent = input.config;
  pc.optimizer = config;
  const json* m = in.contains("map") ? &in["map"] : nullptr;
  if (m) {
    if (!m->is_object()) fail("map", "expected an object");
    rejectUnknownKeys(
        *m, "map",
        {"depth_frames", "file", "grid", "center", "fuse_depth", "occupied_voxels", "free_voxels"});
    if (m->contains("grid")) applyGridConfig((*m)["grid"], pc.grid, "map.grid");
  }
  planner::Planner planner(pc, input.frame.camera, input.fpv);
  if (m && m->contains("center")) planner.moveWindow(vec<3>((*m)["center"], "map.center"), true);

  MapSummary summary;
  const auto t0 = std::chrono::steady_clock::now();
  auto integrate = [&](const geometry::DepthImage& depth, const geometry::Pose& pose,
                       const std::string& where) {
    try {
      planner.integrateDepth(depth, pose);
    } catch (const std::invalid_argument& e) {
      throw InputError(where + ": " + e.what());
    }
    ++summary.depth_frames;
  };
  // The map's extra frames first (older), the snapshot's own frame last (the newest).
  if (m && m->contains("depth_frames")) {
    const json& frames = array((*m)["depth_frames"], "map.depth_frames");
    for (size_t k = 0; k < frames.size(); ++k) {
      const std::string where = "map.depth_frames[" + std::to_string(k) + "]";
      const json& f = frames[k];
      if (!f.is_object()) fail(where, "expected an object {image, pose}");
      rejectUnknownKeys(f, where, {"image", "camera", "pose"});
      if (f.contains("camera")) {
        const geometry::CameraModel cam = cameraFromJson(f["camera"], where + ".camera");
        const auto& a = cam.intrinsics;
        const auto& b = input.frame.camera.intrinsics;
        if (a.width != b.width || a.height != b.height || a.fx != b.fx || a.fy != b.fy ||
            a.cx != b.cx || a.cy != b.cy ||
            !cam.body_from_camera.isApprox(input.frame.camera.body_from_camera)) {
          fail(where + ".camera",
               "a replan's frames all come from the depth camera (omit camera, or give the same)");
        }
      }
      const geometry::Pose pose = poseFromJson(require(f, "pose", where), where + ".pose");
      integrate(readDepthImage(require(f, "image", where), input.frame.camera, where + ".image",
                               base_dir),
                pose, where);
    }
  }
  bool fuse =
      true;  // false: the depth image serves the intent only (a saved grid holds it already)
  if (m && m->contains("fuse_depth")) {
    if (!(*m)["fuse_depth"].is_boolean()) fail("map.fuse_depth", "expected true or false");
    fuse = (*m)["fuse_depth"].get<bool>();
  }
  if (fuse) integrate(input.frame.depth, input.frame.pose, "depth");
  if (m && m->contains("file"))
    summary.prior_points = planner.markOccupied(readPriorMap(*m, base_dir));
  // A saved grid's voxels (global indices at the grid's resolution): free, then occupied.
  auto voxelList = [&](const char* key) {
    std::vector<Eigen::Vector3i> out;
    if (!m || !m->contains(key)) return out;
    const std::string where = std::string("map.") + key;
    const json& list = array((*m)[key], where);
    out.reserve(list.size());
    for (std::size_t k = 0; k < list.size(); ++k) {
      const json& v = list[k];
      const std::string at = where + "[" + std::to_string(k) + "]";
      if (!v.is_array() || v.size() != 3) fail(at, "expected [i, j, k], a voxel's integer indices");
      Eigen::Vector3i i;
      for (int d = 0; d < 3; ++d) {
        const json& c = v[static_cast<std::size_t>(d)];
        if (!c.is_number_integer() || std::abs(c.get<long long>()) > 1000000)
          fail(at, "expected integer voxel indices");
        i[d] = c.get<int>();
      }
      out.push_back(i);
    }
    return out;
  };
  planner.markFree(voxelList("free_voxels"));
  {
    std::vector<Eigen::Vector3f> centres;
    for (const Eigen::Vector3i& v : voxelList("occupied_voxels")) {
      centres.push_back(map::voxelCenter(v, pc.grid.resolution).cast<float>());
    }
    summary.prior_points += planner.markOccupied(centres);
  }
  summary.fusion_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  planner::ReplanRequest request;
  request.start.col(0) =
      in.contains("position") ? vec<3>(in["position"], "position") : input.frame.pose.position;
  request.start.col(1) =
      in.contains("velocity") ? vec<3>(in["velocity"], "velocity") : Eigen::Vector3d::Zero();
  request.start.col(2) = in.contains("acceleration") ? vec<3>(in["acceleration"], "acceleration")
                                                     : Eigen::Vector3d::Zero();
  request.depth = &input.frame.depth;
  request.depth_pose = input.frame.pose;
  request.throttle = throttle;
  std::optional<FilterRun> filtered;
  if (input.rc) {
    request.rc = input.rc;
  } else {
    filtered = filterGaze(input);
    request.gaze = filtered->gaze;
  }
  planner::Plan plan;
  try {
    plan = planner.replan(request);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("replan: ") + e.what());
  }
  json out;
  out["intent"] = intentReport(input, filtered, plan.intent, plan.intent_ms);
  out["throttle"] = throttle;
  out["desired_speed"] = plan.desired_speed;
  out["status"] = planner::toString(plan.status);
  if (!plan.reason.empty()) out["reason"] = plan.reason;
  out["plan"] = nullptr;
  if (plan.optimized) {
    map::BinaryOccupancy occupancy;
    planner.grid().extractOccupancy(occupancy);
    for (std::uint8_t o : occupancy.occupied) summary.occupied_voxels += o;
    summary.esdf_ms = plan.esdf_ms;
    traj::OptimizationProblem problem;  // as the facade posed it, for the report
    problem.start = request.start;
    problem.target = plan.intent.target.point;
    const std::vector<Eigen::Vector3d>& path = plan.intent.path.path;
    if (path.size() > 2) problem.path.assign(path.begin() + 1, path.end() - 1);
    out["plan"] = resultJson(problem, plan.result, plan.optimize_ms, summary, planner.esdf(),
                             input.rc ? "straight" : "topological_path");
  }
  return out;
}

json parseDocument(const std::string& text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse errors, and numbers beyond double's range
    throw InputError(what + ": malformed JSON (" + std::string(e.what()) + ")");
  }
}

}  // namespace

traj::OptimizerConfig parseOptimizerConfig(const std::string& json_text, traj::OptimizerConfig c) {
  const json j = parseDocument(json_text, "config");
  if (!j.is_object()) fail("config", "expected an object");
  rejectUnknownKeys(j, "",
                    {"drone_radius", "safety_margin", "limits", "piece_length", "kappa",
                     "max_kappa", "weights", "visibility", "solver", "check", "max_restarts",
                     "restart_collision_gain", "restart_iterations"});
  if (j.contains("drone_radius")) c.drone_radius = positive(j["drone_radius"], "drone_radius");
  if (j.contains("safety_margin"))
    c.safety_margin = nonNegative(j["safety_margin"], "safety_margin");
  if (j.contains("limits")) applyLimits(j["limits"], c.limits, "limits");
  if (j.contains("piece_length")) c.piece_length = positive(j["piece_length"], "piece_length");
  auto integer = [&](const json& v, const std::string& field, int lo) {
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > 1000000) {
      fail(field, "expected an integer >= " + std::to_string(lo));
    }
    return v.get<int>();
  };
  if (j.contains("kappa")) c.kappa = integer(j["kappa"], "kappa", 1);
  if (j.contains("max_kappa")) c.max_kappa = integer(j["max_kappa"], "max_kappa", 1);
  if (j.contains("weights")) applyWeights(j["weights"], c.weights, "weights");
  if (j.contains("visibility")) {
    const json& v = j["visibility"];
    if (!v.is_object()) fail("visibility", "expected an object");
    rejectUnknownKeys(v, "visibility", {"balls", "rho", "form", "point_stride"});
    if (v.contains("point_stride"))
      c.visibility.point_stride = integer(v["point_stride"], "visibility.point_stride", 1);
    if (v.contains("balls")) c.visibility.balls = integer(v["balls"], "visibility.balls", 2);
    if (v.contains("rho")) c.visibility.rho = positive(v["rho"], "visibility.rho");
    if (v.contains("form")) {
      const std::string f = v["form"].is_string() ? v["form"].get<std::string>() : "";
      if (f == "ratio")
        c.visibility.form = traj::VisibilityForm::kRatio;
      else if (f == "iros2021")
        c.visibility.form = traj::VisibilityForm::kIros2021;
      else
        fail("visibility.form", "expected \"ratio\" (this paper) or \"iros2021\"");
    }
  }
  if (j.contains("solver")) {
    const json& s = j["solver"];
    if (!s.is_object()) fail("solver", "expected an object");
    rejectUnknownKeys(s, "solver",
                      {"memory", "g_epsilon", "past", "delta", "max_iterations", "max_linesearch"});
    if (s.contains("memory")) c.solver.memory = integer(s["memory"], "solver.memory", 1);
    if (s.contains("g_epsilon"))
      c.solver.g_epsilon = nonNegative(s["g_epsilon"], "solver.g_epsilon");
    if (s.contains("past")) c.solver.past = integer(s["past"], "solver.past", 0);
    if (s.contains("delta")) c.solver.delta = nonNegative(s["delta"], "solver.delta");
    if (s.contains("max_iterations"))
      c.solver.max_iterations = integer(s["max_iterations"], "solver.max_iterations", 0);
    if (s.contains("max_linesearch"))
      c.solver.max_linesearch = integer(s["max_linesearch"], "solver.max_linesearch", 1);
  }
  if (j.contains("check")) {
    const json& k = j["check"];
    if (!k.is_object()) fail("check", "expected an object");
    rejectUnknownKeys(k, "check", {"spacing", "limit_tolerance"});
    if (k.contains("spacing")) c.check.spacing = positive(k["spacing"], "check.spacing");
    if (k.contains("limit_tolerance"))
      c.check.limit_tolerance = nonNegative(k["limit_tolerance"], "check.limit_tolerance");
  }
  if (j.contains("max_restarts")) c.max_restarts = integer(j["max_restarts"], "max_restarts", 0);
  if (j.contains("restart_collision_gain")) {
    c.restart_collision_gain = positive(j["restart_collision_gain"], "restart_collision_gain");
  }
  if (j.contains("restart_iterations"))
    c.restart_iterations = integer(j["restart_iterations"], "restart_iterations", 1);
  return c;
}

traj::OptimizerConfig loadOptimizerConfig(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parseOptimizerConfig(ss.str());
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

std::string optimizerConfigJson(const traj::OptimizerConfig& c) {
  const char* form = c.visibility.form == traj::VisibilityForm::kRatio ? "ratio" : "iros2021";
  return json{
      {"drone_radius", c.drone_radius},
      {"safety_margin", c.safety_margin},
      {"limits", {{"v", c.limits.v}, {"a", c.limits.a}, {"j", c.limits.j}}},
      {"piece_length", c.piece_length},
      {"kappa", c.kappa},
      {"max_kappa", c.max_kappa},
      {"weights",
       {{"energy", c.weights.energy},
        {"time", c.weights.time},
        {"feasibility", c.weights.feasibility},
        {"collision", c.weights.collision},
        {"visibility", c.weights.visibility},
        {"uniformity", c.weights.uniformity},
        {"speed", c.weights.speed}}},
      {"visibility",
       {{"balls", c.visibility.balls},
        {"rho", c.visibility.rho},
        {"form", form},
        {"point_stride", c.visibility.point_stride}}},
      {"solver",
       {{"memory", c.solver.memory},
        {"g_epsilon", c.solver.g_epsilon},
        {"past", c.solver.past},
        {"delta", c.solver.delta},
        {"max_iterations", c.solver.max_iterations},
        {"max_linesearch", c.solver.max_linesearch}}},
      {"check", {{"spacing", c.check.spacing}, {"limit_tolerance", c.check.limit_tolerance}}},
      {"max_restarts", c.max_restarts},
      {"restart_collision_gain", c.restart_collision_gain},
      {"restart_iterations", c.restart_iterations}}
      .dump();
}

namespace {

json cameraJson(const geometry::CameraModel& c) {
  json rows = json::array();
  const Eigen::Matrix4d m = c.body_from_camera.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return {{"width", c.intrinsics.width}, {"height", c.intrinsics.height}, {"fx", c.intrinsics.fx},
          {"fy", c.intrinsics.fy},       {"cx", c.intrinsics.cx},         {"cy", c.intrinsics.cy},
          {"T_body_camera", rows}};
}
json vec3Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
json voxelsJson(const std::vector<Eigen::Vector3i>& voxels) {
  json out = json::array();
  for (const Eigen::Vector3i& v : voxels) out.push_back({v.x(), v.y(), v.z()});
  return out;
}

}  // namespace

std::string trajectoryPiecesJson(const traj::Trajectory& trajectory) {
  return piecesJson(trajectory).dump();
}

std::string replanSnapshotJson(const ReplanSnapshot& s, const std::string& depth_png) {
  const planner::ReplanRequest& r = s.request;
  const map::LocalGridConfig& g = s.config.grid;
  json grid = {{"size", vec3Json(g.size)},   {"resolution", g.resolution},
               {"min_range", g.min_range},   {"max_range", g.max_range},
               {"pixel_skip", g.pixel_skip}, {"occupied_threshold", g.occupied_threshold},
               {"virtual_floor", nullptr},   {"virtual_ceiling", nullptr}};
  if (g.virtual_floor)
    grid["virtual_floor"] = *g.virtual_floor;
  else
    grid.erase("virtual_floor");
  if (g.virtual_ceiling)
    grid["virtual_ceiling"] = *g.virtual_ceiling;
  else
    grid.erase("virtual_ceiling");
  const Eigen::Quaterniond& q = r.depth_pose.orientation;
  json out = {
      {"mode", "replan"},
      {"depth", {{"image", depth_png}, {"camera", cameraJson(s.depth_camera)}}},
      {"fpv", {{"camera", cameraJson(s.fpv_camera)}}},
      {"pose", {{"p", vec3Json(r.depth_pose.position)}, {"q", {q.w(), q.x(), q.y(), q.z()}}}},
      {"position", vec3Json(r.start.col(0))},
      {"velocity", vec3Json(r.start.col(1))},
      {"acceleration", vec3Json(r.start.col(2))},
      {"time", s.time},
      {"throttle", r.throttle},
      {"intent",
       {{"throttle",
         {{"max_speed", s.config.intent.throttle.max_speed},
          {"deadzone", s.config.intent.throttle.deadzone}}}}},
      {"optimizer", json::parse(optimizerConfigJson(s.config.optimizer))},
      {"map",
       {{"grid", grid},
        {"center", vec3Json(s.window_center)},
        {"fuse_depth", false},
        {"free_voxels", voxelsJson(s.free)},
        {"occupied_voxels", voxelsJson(s.occupied)}}}};
  if (r.gaze) {
    out["fixation"] = {{"u", r.gaze->pixel.x()},
                       {"v", r.gaze->pixel.y()},
                       {"t", r.gaze->t},
                       {"state", intent::toString(r.gaze->state)},
                       {"support", r.gaze->support}};
  } else if (r.rc) {
    out["rc"] = {{"roll", r.rc->roll}, {"pitch", r.rc->pitch}, {"climb", r.rc->climb}};
  }
  return out.dump();
}

std::string solvePlanProblem(const std::string& json_text, const traj::OptimizerConfig& config,
                             const std::string& base_dir) {
  const json in = parseDocument(json_text, "problem");
  if (!in.is_object()) fail("problem", "expected a JSON object");
  const json& mode = require(in, "mode", "");
  if (!mode.is_string()) fail("mode", "expected a string");
  const std::string m = mode.get<std::string>();
  json out;
  if (m == "minco") {
    out = solveMinco(in);
  } else if (m == "optimize") {
    out = solveOptimize(in, config, base_dir);
  } else if (m == "intent") {
    out = solveIntent(in, base_dir);
  } else if (m == "replan") {
    out = solveReplan(in, config, base_dir);
  } else {
    fail("mode", "unknown mode '" + m + "' (minco, optimize, intent, replan)");
  }
  return out.dump();
}

}  // namespace gpa::server
