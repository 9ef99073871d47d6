#include <chrono>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "hardware/json/field_reader.hpp"
#include "planner/map/occupancy_grid.hpp"
#include "planner/planner/planner.hpp"
#include "server/files/input_error.hpp"
#include "server/files/map_files.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/intent_input.hpp"
#include "server/offline/plan/problem_modes.hpp"
#include "server/offline/plan/replan_problem.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

namespace {

// A replan problem posed: the planner facade with its grid, the request, and what the report
// tells of them. Heap-held (request.depth points into it).
struct PosedReplan {
  std::unique_ptr<planner::Planner> planner;
  IntentInput input;
  std::optional<FilterRun> filtered;
  MapSummary summary;
  planner::ReplanRequest request;  // request.depth -> input.frame.depth
};

// The depth image (and the map's extra frames, prior file or saved voxels) fused into the local
// grid, and the request: the filtered gaze (or the sticks), the start, the throttle.
std::unique_ptr<PosedReplan> poseReplan(const Field& in, traj::OptimizerConfig config,
                                        const std::string& base_dir) {
  auto posed = std::make_unique<PosedReplan>();
  in.allowOnly({"mode", "depth", "fpv", "pose", "gaze", "fixation", "rc", "time", "intent",
                "throttle", "position", "velocity", "acceleration", "map", "optimizer", "limits",
                "weights"});
  // (settings first: they fail before any file is read)
  if (const auto o = in.find("optimizer")) config = applyOptimizerConfig(*o, config);
  posed->input = parseIntentInput(in, base_dir);
  const IntentInput& input = posed->input;
  const double throttle = in["throttle"].number(0.0, 1.0);
  if (const auto l = in.find("limits")) applyLimits(*l, config.limits);
  if (const auto w = in.find("weights")) applyWeights(*w, config.weights);
  planner::PlannerConfig pc;
  pc.intent = input.config;
  pc.optimizer = config;
  const std::optional<Field> m = in.find("map");
  if (m) {
    m->allowOnly({"depth_frames", "file", "grid", "center", "fuse_depth", "occupied_voxels",
                  "free_voxels", "voxels"});
    if (const auto g = m->find("grid")) applyGridConfig(*g, pc.grid);
  }
  posed->planner = std::make_unique<planner::Planner>(pc, input.frame.camera, input.fpv);
  planner::Planner& planner = *posed->planner;
  if (const auto center = m ? m->find("center") : std::nullopt)
    planner.moveWindow(center->vec<3>(), true);

  MapSummary& summary = posed->summary;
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
  std::vector<Eigen::Vector3i> free = voxelList("free_voxels"),
                               occupied = voxelList("occupied_voxels");
  // Or all of them at once, a gzip file of the states of a box (map_files.hpp).
  if (const auto voxels = m ? m->find("voxels") : std::nullopt) {
    voxels->allowOnly({"file", "min", "size"});
    map::VoxelBox box;
    box.resolution = pc.grid.resolution;
    box.min_index = (*voxels)["min"].integers(3, -1000000, 1000000);
    box.size = (*voxels)["size"].integers(3, 0, 100000);
    const Field file = (*voxels)["file"];
    std::vector<Eigen::Vector3i> more_free, more_occupied;
    try {
      voxelLists(readVoxelStates(resolvePath(file.nonEmptyString(), base_dir), box), more_free,
                 more_occupied);
    } catch (const InputError& e) {
      throw InputError(file.path() + ": " + e.what());
    }
    free.insert(free.end(), more_free.begin(), more_free.end());
    occupied.insert(occupied.end(), more_occupied.begin(), more_occupied.end());
  }
  planner.markFree(free);
  {
    std::vector<Eigen::Vector3f> centres;
    for (const Eigen::Vector3i& v : occupied) {
      centres.push_back(map::voxelCenter(v, pc.grid.resolution).cast<float>());
    }
    summary.prior_points += planner.markOccupied(centres);
  }
  summary.fusion_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  planner::ReplanRequest& request = posed->request;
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
  if (input.rc) {
    request.rc = input.rc;
    request.rc_heading = input.rc_heading;
  } else {
    posed->filtered = filterGaze(input);
    request.gaze = posed->filtered->gaze;
  }
  return posed;
}

}  // namespace

// One replan (the server's snapshot format), through the same planner facade the runtime uses:
// the problem posed, the intent, then the optimiser at the throttle's speed.
json solveReplan(const Field& in, traj::OptimizerConfig config, const std::string& base_dir) {
  const std::unique_ptr<PosedReplan> posed = poseReplan(in, std::move(config), base_dir);
  planner::Planner& planner = *posed->planner;
  const planner::ReplanRequest& request = posed->request;
  const IntentInput& input = posed->input;
  const std::optional<FilterRun>& filtered = posed->filtered;
  MapSummary& summary = posed->summary;
  planner::Plan plan;
  try {
    plan = planner.replan(request);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("replan: ") + e.what());
  }
  json out;
  out["intent"] = intentReport(input, filtered, plan.intent, plan.intent_ms);
  out["throttle"] = request.throttle;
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

namespace gpa::server {

std::unique_ptr<ReplanProblem> readReplanProblem(const std::filesystem::path& file,
                                                 const traj::OptimizerConfig& config) {
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  const nlohmann::json doc = problem::parseDocument(text.str(), file.string());
  if (!doc.is_object()) throw InputError(file.string() + ": expected a JSON object");
  try {
    const fields::Field root(doc);
    if (root["mode"].string() != "replan") root["mode"].fail("expected \"replan\"");
    std::unique_ptr<problem::PosedReplan> posed =
        problem::poseReplan(root, config, file.parent_path().string());
    auto out = std::make_unique<ReplanProblem>();
    out->planner = std::move(posed->planner);
    out->depth = std::move(posed->input.frame.depth);
    out->request = posed->request;
    out->request.depth = &out->depth;
    return out;
  } catch (const fields::FieldError& e) {
    throw InputError(file.string() + ": " + e.what());
  }
}

}  // namespace gpa::server
