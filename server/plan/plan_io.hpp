// gpa-plan's JSON problem format (server/README.md, gpa-plan) and the planner config files
// (assets/config/*.json). nlohmann-json stays inside plan_io.cpp.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planner/planner/planner.hpp"
#include "planner/traj/optimizer_config.hpp"
#include "server/plan/input_error.hpp"

namespace gpa::server {

// Applies a planner config document on top of `base`; every key is optional, unknown keys are
// errors. Throws InputError.
traj::OptimizerConfig parseOptimizerConfig(const std::string& json_text,
                                           traj::OptimizerConfig base = {});
// Reads a config file; throws InputError naming the file on a missing or malformed file.
traj::OptimizerConfig loadOptimizerConfig(const std::string& path);

// The inverse of parseOptimizerConfig: every key, so that parsing it gives `config` back.
std::string optimizerConfigJson(const traj::OptimizerConfig& config);

// One replan of the runtime, as gpa-plan's replan problem that reproduces it (gpa-server's replan
// snapshots): the planner settings gpa-server can change (the optimiser's config, the throttle
// mapping, the grid), both cameras, the start state, the filtered gaze (or the sticks) and the
// throttle, the depth frame (written by the caller as a 16-bit PNG: only depth in whole
// millimetres survives it exactly) and the local grid's voxels in their three states, with the
// window where it was ("fuse_depth": false, since the grid already holds the frame).
struct ReplanSnapshot {
  planner::PlannerConfig config;
  geometry::CameraModel depth_camera, fpv_camera;
  planner::ReplanRequest request;  // request.depth: the frame
  double time = 0.0;               // of the replan (the filtered gaze's evaluation time)
  Eigen::Vector3d window_center = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3i> occupied, free;  // global voxel indices
};
// The problem document; `depth_png` is the depth file's name as the document gives it.
std::string replanSnapshotJson(const ReplanSnapshot& snapshot, const std::string& depth_png);
// A trajectory's pieces as gpa-plan prints them: [{duration, coefficients: 3 rows of 6}].
std::string trajectoryPiecesJson(const traj::Trajectory& trajectory);

// Solves one problem ("mode": "minco", "optimize", "intent" or "replan") and returns the result
// document. Files the problem names (depth images, map files) are read relative to base_dir when
// not absolute.
std::string solvePlanProblem(const std::string& json_text, const traj::OptimizerConfig& config,
                             const std::string& base_dir = "");

}  // namespace gpa::server
