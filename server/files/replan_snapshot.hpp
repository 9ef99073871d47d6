// gpa-server's replan snapshots: one replan of the runtime written as gpa-plan's replan problem
// that reproduces it (see ReplanSnapshot), and a trajectory's pieces as gpa-plan prints them.
// nlohmann-json stays in the .cpp.
#pragma once

#include <Eigen/Core>
#include <string>

#include "planner/planner/planner.hpp"
#include "server/files/map_files.hpp"

namespace gpa::server {

// One replan of the runtime, as gpa-plan's replan problem that reproduces it (gpa-server's replan
// snapshots): the planner settings gpa-server can change (the optimiser's config, the throttle
// mapping, the grid), both cameras, the start state, the filtered gaze (or the sticks) and the
// throttle, the depth frame (written by the caller as a 16-bit PNG: only depth in whole
// millimetres survives it exactly) and the local grid's voxels in their three states (written by
// the caller as a gzip file of voxel states, map_files.hpp), with the window where it was
// ("fuse_depth": false, since the grid already holds the frame).
struct ReplanSnapshot {
  planner::PlannerConfig config;
  geometry::CameraModel depth_camera, fpv_camera;
  planner::ReplanRequest request;  // request.depth: the frame
  double time = 0.0;               // of the replan (the filtered gaze's evaluation time)
  Eigen::Vector3d window_center = Eigen::Vector3d::Zero();
  VoxelStates voxels;  // the local grid's known voxels (global indices)
};
// The problem document; `depth_png` and `voxels_file` are the files' names as the document gives
// them.
std::string replanSnapshotJson(const ReplanSnapshot& snapshot, const std::string& depth_png,
                               const std::string& voxels_file);
// A trajectory's pieces as gpa-plan prints them: [{duration, coefficients: 3 rows of 6}].
std::string trajectoryPiecesJson(const traj::Trajectory& trajectory);

}  // namespace gpa::server
