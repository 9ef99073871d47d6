#include "server/files/problem_io.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/files/input_error.hpp"
#include "server/files/map_files.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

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
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > 1e-3) qf.fail("not a unit quaternion [w, x, y, z]");
  // A machine-written unit quaternion is kept to the bit (normalising it again can move it by an
  // ulp, and a replan snapshot would no longer reproduce its replan); a hand-typed one is
  // normalised.
  pose.orientation = Eigen::Quaterniond(q(0), q(1), q(2), q(3));
  if (std::abs(norm - 1.0) > 1e-12) pose.orientation.normalize();
  return pose;
}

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

json cameraJson(const geometry::CameraModel& c) {
  json rows = json::array();
  const Eigen::Matrix4d m = c.body_from_camera.matrix();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return {{"width", c.intrinsics.width}, {"height", c.intrinsics.height}, {"fx", c.intrinsics.fx},
          {"fy", c.intrinsics.fy},       {"cx", c.intrinsics.cx},         {"cy", c.intrinsics.cy},
          {"T_body_camera", rows}};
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

geometry::DepthImage readDepthImage(const Field& image, const geometry::CameraModel& camera,
                                    const std::string& base_dir) {
  const std::string path = resolvePath(image.nonEmptyString(), base_dir);
  try {
    return readDepthPng(path, camera.intrinsics.width, camera.intrinsics.height);
  } catch (const InputError& e) {
    throw InputError(image.path() + ": " + e.what());
  }
}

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

json parseDocument(const std::string& text, const std::string& what) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse errors, and numbers beyond double's range
    throw InputError(what + ": malformed JSON (" + std::string(e.what()) + ")");
  }
}

}  // namespace gpa::server::problem
