#include "server/files/replan_snapshot.hpp"

#include <nlohmann/json.hpp>

#include "server/files/optimizer_config_io.hpp"
#include "server/files/problem_io.hpp"

namespace gpa::server {
namespace {

using nlohmann::json;

json vec3Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

std::string trajectoryPiecesJson(const traj::Trajectory& trajectory) {
  return problem::piecesJson(trajectory).dump();
}

std::string replanSnapshotJson(const ReplanSnapshot& s, const std::string& depth_png,
                               const std::string& voxels_file) {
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
      {"depth", {{"image", depth_png}, {"camera", problem::cameraJson(s.depth_camera)}}},
      {"fpv", {{"camera", problem::cameraJson(s.fpv_camera)}}},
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
        {"voxels",
         {{"file", voxels_file},
          {"min",
           {s.voxels.box.min_index.x(), s.voxels.box.min_index.y(), s.voxels.box.min_index.z()}},
          {"size", {s.voxels.box.size.x(), s.voxels.box.size.y(), s.voxels.box.size.z()}}}}}}};
  if (r.gaze) {
    out["fixation"] = {{"u", r.gaze->pixel.x()},
                       {"v", r.gaze->pixel.y()},
                       {"t", r.gaze->t},
                       {"state", intent::toString(r.gaze->state)},
                       {"support", r.gaze->support}};
  } else if (r.rc) {
    out["rc"] = {{"roll", r.rc->roll}, {"pitch", r.rc->pitch}, {"climb", r.rc->climb}};
    if (r.rc_heading) out["rc"]["heading"] = *r.rc_heading;
  }
  return out.dump();
}

}  // namespace gpa::server
