// The parts of gpa-plan's problems that several modes read or write (private to
// server/offline/plan): boundary states, poses, cameras, the local grid's settings, depth images
// and prior map files, the optimiser's settings, and the optimize result document. Readers take a
// fields::Field and throw fields::FieldError naming the field, or InputError naming the field and
// the file.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/map/esdf.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/traj/optimizer_config.hpp"
#include "planner/traj/trajectory_optimizer.hpp"

namespace gpa::fields {
class Field;
}

namespace gpa::server::problem {

// ---- Readers -------------------------------------------------------------------------------

// [p, v, a] as a 3x3 boundary state.
traj::BoundaryState stateFromArray(const fields::Field& f);
// A file named in the problem: absolute, or relative to the problem file's folder.
std::string resolvePath(const std::string& path, const std::string& base_dir);
// {p, q}: the body position and the unit quaternion [w, x, y, z] (body to world).
geometry::Pose poseFromJson(const fields::Field& f);
// T_body_camera: a 4 x 4 rigid transform, given as four rows.
Eigen::Isometry3d rigidFromJson(const fields::Field& f);
// {width, height, fx, fy, cx, cy, T_body_camera?}.
geometry::CameraModel cameraFromJson(const fields::Field& f);
// "map.grid": overrides of the local grid's settings, checked together (map::validate).
void applyGridConfig(const fields::Field& g, map::LocalGridConfig& c);
// The 16-bit depth PNG the field names, read against the camera's size.
geometry::DepthImage readDepthImage(const fields::Field& image, const geometry::CameraModel& camera,
                                    const std::string& base_dir);
// "map.file": the prior map's occupied points (a .pcd cloud or a .bt octree), errors prefixed
// with the field.
std::vector<Eigen::Vector3f> readPriorMap(const fields::Field& file, const std::string& base_dir);
// The optimiser's settings (optimizer_config_io.cpp): every key optional, on top of the given ones.
void applyWeights(const fields::Field& w, traj::PenaltyWeights& weights);
void applyLimits(const fields::Field& l, traj::DynamicLimits& limits);
traj::OptimizerConfig applyOptimizerConfig(const fields::Field& j, traj::OptimizerConfig c);
// A document's text parsed; "<what>: malformed JSON (...)" otherwise.
nlohmann::json parseDocument(const std::string& text, const std::string& what);

// What a map gave the planner, for the result document.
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

// ---- Writers -------------------------------------------------------------------------------

// [{duration, coefficients: 3 rows of 6}], ascending powers of local time.
nlohmann::json piecesJson(const traj::Trajectory& trajectory);
nlohmann::json costJson(const traj::CostBreakdown& c);
nlohmann::json arr3(const Eigen::Vector3d& v);
// The inverse of cameraFromJson (every key).
nlohmann::json cameraJson(const geometry::CameraModel& camera);
nlohmann::json polylineJson(const std::vector<Eigen::Vector3d>& points);
// The optimize-mode result document for a finished solve (with its map's summary, if any).
nlohmann::json resultJson(const traj::OptimizationProblem& problem,
                          const traj::OptimizationResult& r, double ms,
                          const std::optional<MapSummary>& map_summary, const map::Esdf& esdf,
                          const std::string& warm_start);

}  // namespace gpa::server::problem
