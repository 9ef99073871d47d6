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

#include "hardware/json/field_reader.hpp"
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

using fields::Field;
using nlohmann::json;

// [p, v, a] as a 3x3 boundary state.
traj::BoundaryState stateFromArray(const Field& f) {
  if (!f.isArray() || f.value().size() != 3) f.expected("[p, v, a], three 3-vectors");
  traj::BoundaryState s;
  for (int c = 0; c < 3; ++c) s.col(c) = f[static_cast<std::size_t>(c)].vec<3>();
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

json solveMinco(const Field& in) {
  in.allowOnly({"mode", "head", "tail", "waypoints", "durations"});
  const traj::BoundaryState head = stateFromArray(in["head"]);
  const traj::BoundaryState tail = stateFromArray(in["tail"]);
  const Field wp = in["waypoints"];
  const std::size_t waypoints = wp.size();
  const Field du = in["durations"];
  const std::size_t durations = du.size();
  if (durations != waypoints + 1) {
    du.fail("expected " + std::to_string(waypoints + 1) +
            " durations (one more than waypoints), got " + std::to_string(durations));
  }
  const int M = static_cast<int>(durations);
  Eigen::Matrix3Xd q(3, M - 1);
  Eigen::VectorXd T(M);
  for (int i = 0; i + 1 < M; ++i) q.col(i) = wp[static_cast<std::size_t>(i)].vec<3>();
  for (int i = 0; i < M; ++i) T(i) = du[static_cast<std::size_t>(i)].positive();
  traj::MincoS3 minco;
  minco.reset(head, tail, M);
  minco.setParameters(q, T);
  return {{"pieces", piecesJson(minco.trajectory())}, {"energy", minco.energy()}};
}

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

// A file named in the problem: absolute, or relative to the problem file's folder.
std::string resolvePath(const std::string& path, const std::string& base_dir) {
  if (path.empty() || path[0] == '/' || base_dir.empty()) return path;
  return base_dir + "/" + path;
}

geometry::Pose poseFromJson(const Field& f) {
  f.object("{p, q}").allowOnly({"p", "q"});
  geometry::Pose pose;
  pose.position = f["p"].vec<3>();
  const Field qf = f["q"];
  const Eigen::Vector4d q = qf.vec<4>();
  if (std::abs(q.norm() - 1.0) > 1e-3) qf.fail("not a unit quaternion [w, x, y, z]");
  pose.orientation = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized();
  return pose;
}

// T_body_camera: a 4 x 4 rigid transform, given as four rows.
Eigen::Isometry3d rigidFromJson(const Field& f) {
  if (!f.isArray() || f.value().size() != 4)
    f.expected("a 4 x 4 matrix (four rows of four numbers)");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) m.row(r) = f[static_cast<std::size_t>(r)].vec<4>().transpose();
  const Eigen::Matrix3d rot = m.topLeftCorner<3, 3>();
  if (!(rot.transpose() * rot).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
      std::abs(rot.determinant() - 1.0) > 1e-6 ||
      !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
    f.fail(
        "not a rigid transform (rotation must be orthonormal with determinant 1, last row [0, 0, "
        "0, 1])");
  }
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = rot;
  t.translation() = m.topRightCorner<3, 1>();
  return t;
}

geometry::CameraModel cameraFromJson(const Field& f) {
  f.allowOnly({"width", "height", "fx", "fy", "cx", "cy", "T_body_camera"});
  geometry::CameraModel cam;
  cam.intrinsics.width = f["width"].integer(1, 16384);
  cam.intrinsics.height = f["height"].integer(1, 16384);
  cam.intrinsics.fx = f["fx"].positive();
  cam.intrinsics.fy = f["fy"].positive();
  cam.intrinsics.cx = f["cx"].number();
  cam.intrinsics.cy = f["cy"].number();
  if (const auto t = f.find("T_body_camera")) cam.body_from_camera = rigidFromJson(*t);
  return cam;
}

void applyGridConfig(const Field& g, map::LocalGridConfig& c) {
  g.allowOnly({"size", "resolution", "min_range", "max_range", "pixel_skip", "occupied_threshold",
               "virtual_floor", "virtual_ceiling"});
  if (const auto size = g.find("size")) {
    c.size = size->vec<3>();
    if (!(c.size.array() > 0.0).all()) size->fail("every edge must be positive");
  }
  c.resolution = g.positiveOr("resolution", c.resolution);
  c.min_range = g.nonNegativeOr("min_range", c.min_range);
  c.max_range = g.positiveOr("max_range", c.max_range);
  if (const auto skip = g.find("pixel_skip")) c.pixel_skip = skip->integer(1, 64);
  c.occupied_threshold = g.positiveOr("occupied_threshold", c.occupied_threshold);
  if (const auto floor = g.find("virtual_floor")) c.virtual_floor = floor->number();
  if (const auto ceiling = g.find("virtual_ceiling")) c.virtual_ceiling = ceiling->number();
  if (const std::string e = map::validate(c); !e.empty()) g.fail(e);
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

geometry::DepthImage readDepthImage(const Field& image, const geometry::CameraModel& camera,
                                    const std::string& base_dir) {
  const std::string path = resolvePath(image.nonEmptyString(), base_dir);
  try {
    return readDepthPng(path, camera.intrinsics.width, camera.intrinsics.height);
  } catch (const InputError& e) {
    throw InputError(image.path() + ": " + e.what());
  }
}

// "map.file": the prior map's occupied points (a .pcd cloud or a .bt octree), errors prefixed
// with the field.
std::vector<Eigen::Vector3f> readPriorMap(const Field& file, const std::string& base_dir) {
  const std::string path = resolvePath(file.nonEmptyString(), base_dir);
  auto endsWith = [&](const std::string& e) {
    return path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0;
  };
  if (!endsWith(".pcd") && !endsWith(".bt"))
    file.fail("'" + path + "': expected a .pcd or .bt file");
  try {
    if (endsWith(".pcd")) return readPointCloudPcd(path);
    return readOctreeBt(path).occupiedVoxelCenters();
  } catch (const InputError& e) {
    const std::string what = e.what();
    throw InputError(what.rfind(file.path(), 0) == 0 ? what : file.path() + ": " + what);
  }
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

void applyWeights(const Field& w, traj::PenaltyWeights& weights) {
  w.allowOnly({"energy", "time", "feasibility", "collision", "visibility", "uniformity", "speed"});
  weights.energy = w.nonNegativeOr("energy", weights.energy);
  weights.time = w.nonNegativeOr("time", weights.time);
  weights.feasibility = w.nonNegativeOr("feasibility", weights.feasibility);
  weights.collision = w.nonNegativeOr("collision", weights.collision);
  weights.visibility = w.nonNegativeOr("visibility", weights.visibility);
  weights.uniformity = w.nonNegativeOr("uniformity", weights.uniformity);
  weights.speed = w.nonNegativeOr("speed", weights.speed);
}

void applyLimits(const Field& l, traj::DynamicLimits& limits) {
  l.allowOnly({"v", "a", "j"});
  limits.v = l.positiveOr("v", limits.v);
  limits.a = l.positiveOr("a", limits.a);
  limits.j = l.positiveOr("j", limits.j);
}

// A planner config document (every key optional) applied on top of `c`.
traj::OptimizerConfig applyOptimizerConfig(const Field& j, traj::OptimizerConfig c) {
  j.allowOnly({"drone_radius", "safety_margin", "limits", "piece_length", "kappa", "max_kappa",
               "weights", "visibility", "solver", "check", "max_restarts", "restart_collision_gain",
               "restart_iterations"});
  constexpr int kMaxCount = 1000000;
  c.drone_radius = j.positiveOr("drone_radius", c.drone_radius);
  c.safety_margin = j.nonNegativeOr("safety_margin", c.safety_margin);
  if (const auto l = j.find("limits")) applyLimits(*l, c.limits);
  c.piece_length = j.positiveOr("piece_length", c.piece_length);
  auto integer = [&](const Field& f, const char* key, int& target, int lo) {
    if (const auto v = f.find(key)) target = v->integer(lo, kMaxCount);
  };
  integer(j, "kappa", c.kappa, 1);
  integer(j, "max_kappa", c.max_kappa, 1);
  if (const auto w = j.find("weights")) applyWeights(*w, c.weights);
  if (const auto v = j.find("visibility")) {
    v->allowOnly({"balls", "rho", "form", "point_stride"});
    integer(*v, "point_stride", c.visibility.point_stride, 1);
    integer(*v, "balls", c.visibility.balls, 2);
    c.visibility.rho = v->positiveOr("rho", c.visibility.rho);
    if (const auto form = v->find("form")) {
      c.visibility.form = form->oneOf<traj::VisibilityForm>(
          {{"ratio", traj::VisibilityForm::kRatio}, {"iros2021", traj::VisibilityForm::kIros2021}});
    }
  }
  if (const auto s = j.find("solver")) {
    s->allowOnly({"memory", "g_epsilon", "past", "delta", "max_iterations", "max_linesearch"});
    integer(*s, "memory", c.solver.memory, 1);
    c.solver.g_epsilon = s->nonNegativeOr("g_epsilon", c.solver.g_epsilon);
    integer(*s, "past", c.solver.past, 0);
    c.solver.delta = s->nonNegativeOr("delta", c.solver.delta);
    integer(*s, "max_iterations", c.solver.max_iterations, 0);
    integer(*s, "max_linesearch", c.solver.max_linesearch, 1);
  }
  if (const auto k = j.find("check")) {
    k->allowOnly({"spacing", "limit_tolerance"});
    c.check.spacing = k->positiveOr("spacing", c.check.spacing);
    c.check.limit_tolerance = k->nonNegativeOr("limit_tolerance", c.check.limit_tolerance);
  }
  integer(j, "max_restarts", c.max_restarts, 0);
  c.restart_collision_gain = j.positiveOr("restart_collision_gain", c.restart_collision_gain);
  integer(j, "restart_iterations", c.restart_iterations, 1);
  return c;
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

// ---- intent and replan modes ---------------------------------------------------------------

// "intent": the intent tunables, every key optional (defaults: planner/intent/*.hpp).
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
  if (const auto r = group("rc", {"deadzone"})) set(r, "deadzone", c.rc.deadzone, true);
  if (const std::string e = intent::validate(c); !e.empty()) throw InputError(j.path() + "." + e);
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
    rc.object("{roll, pitch, climb}").allowOnly({"roll", "pitch", "climb"});
    intent::RcSticks sticks;
    sticks.roll = rc.find("roll") ? rc["roll"].number(-1.0, 1.0) : sticks.roll;
    sticks.pitch = rc.find("pitch") ? rc["pitch"].number(-1.0, 1.0) : sticks.pitch;
    sticks.climb = rc.find("climb") ? rc["climb"].number(-1.0, 1.0) : sticks.climb;
    r.rc = sticks;
  }
  if (const auto t = in.find("time")) r.time = t->number();
  r.frame.depth = readDepthImage(depth["image"], r.frame.camera, base_dir);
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

json solveIntent(const Field& in, const std::string& base_dir) {
  in.allowOnly({"mode", "depth", "fpv", "pose", "gaze", "rc", "time", "intent"});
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
json solveReplan(const Field& in, traj::OptimizerConfig config, const std::string& base_dir) {
  in.allowOnly({"mode", "depth", "fpv", "pose", "gaze", "fixation", "rc", "time", "intent",
                "throttle", "position", "velocity", "acceleration", "map", "optimizer", "limits",
                "weights"});
  // (settings first: they fail before any file is read)
  if (const auto o = in.find("optimizer")) config = applyOptimizerConfig(*o, config);
  const IntentInput input = parseIntentInput(in, base_dir);
  const double throttle = in["throttle"].number(0.0, 1.0);
  if (const auto l = in.find("limits")) applyLimits(*l, config.limits);
  if (const auto w = in.find("weights")) applyWeights(*w, config.weights);
  planner::PlannerConfig pc;
  pc.intent = input.config;
  pc.optimizer = config;
  const std::optional<Field> m = in.find("map");
  if (m) {
    m->allowOnly(
        {"depth_frames", "file", "grid", "center", "fuse_depth", "occupied_voxels", "free_voxels"});
    if (const auto g = m->find("grid")) applyGridConfig(*g, pc.grid);
  }
  planner::Planner planner(pc, input.frame.camera, input.fpv);
  if (const auto center = m ? m->find("center") : std::nullopt)
    planner.moveWindow(center->vec<3>(), true);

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
  if (const auto frames = m ? m->find("depth_frames") : std::nullopt) {
    frames->each([&](const Field& f) {
      f.object("{image, pose}").allowOnly({"image", "camera", "pose"});
      if (const auto camera = f.find("camera")) {
        const geometry::CameraModel cam = cameraFromJson(*camera);
        const auto& a = cam.intrinsics;
        const auto& b = input.frame.camera.intrinsics;
        if (a.width != b.width || a.height != b.height || a.fx != b.fx || a.fy != b.fy ||
            a.cx != b.cx || a.cy != b.cy ||
            !cam.body_from_camera.isApprox(input.frame.camera.body_from_camera)) {
          camera->fail(
              "a replan's frames all come from the depth camera (omit camera, or give the same)");
        }
      }
      const geometry::Pose pose = poseFromJson(f["pose"]);
      integrate(readDepthImage(f["image"], input.frame.camera, base_dir), pose, f.path());
    });
  }
  // false: the depth image serves the intent only (a saved grid holds it already)
  const bool fuse = m ? m->booleanOr("fuse_depth", true) : true;
  if (fuse) integrate(input.frame.depth, input.frame.pose, "depth");
  if (const auto file = m ? m->find("file") : std::nullopt) {
    summary.prior_points = planner.markOccupied(readPriorMap(*file, base_dir));
  }
  // A saved grid's voxels (global indices at the grid's resolution): free, then occupied.
  auto voxelList = [&](const char* key) {
    std::vector<Eigen::Vector3i> out;
    const auto list = m ? m->find(key) : std::nullopt;
    if (!list) return out;
    out.reserve(list->size());
    list->each([&](const Field& v) { out.push_back(v.integers(3, -1000000, 1000000)); });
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
  const auto position = in.find("position");
  const auto velocity = in.find("velocity");
  const auto acceleration = in.find("acceleration");
  request.start.col(0) = position ? Eigen::Vector3d(position->vec<3>()) : input.frame.pose.position;
  request.start.col(1) = velocity ? Eigen::Vector3d(velocity->vec<3>()) : Eigen::Vector3d::Zero();
  request.start.col(2) =
      acceleration ? Eigen::Vector3d(acceleration->vec<3>()) : Eigen::Vector3d::Zero();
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
  if (!j.is_object()) throw InputError("config: expected an object");
  try {
    return applyOptimizerConfig(Field(j), c);
  } catch (const fields::FieldError& e) {
    throw InputError(e.what());
  }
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
  if (!in.is_object()) throw InputError("problem: expected a JSON object");
  try {
    const Field problem(in);
    const Field mode = problem["mode"];
    const std::string m = mode.string();
    json out;
    if (m == "minco") {
      out = solveMinco(problem);
    } else if (m == "optimize") {
      out = solveOptimize(problem, config, base_dir);
    } else if (m == "intent") {
      out = solveIntent(problem, base_dir);
    } else if (m == "replan") {
      out = solveReplan(problem, config, base_dir);
    } else {
      mode.fail("unknown mode '" + m + "' (minco, optimize, intent, replan)");
    }
    return out.dump();
  } catch (const fields::FieldError& e) {
    throw InputError(e.what());
  }
}

}  // namespace gpa::server
