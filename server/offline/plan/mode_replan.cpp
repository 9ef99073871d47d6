#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>

#include "hardware/json/field_reader.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/planner/planner.hpp"
#include "server/files/input_error.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/intent_input.hpp"
#include "server/offline/plan/problem_modes.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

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
    request.rc_heading = input.rc_heading;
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

}  // namespace gpa::server::problem
