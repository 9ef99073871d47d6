#include "server/onboard/session/snapshot.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include "server/files/map_files.hpp"
#include "server/files/replan_snapshot.hpp"

namespace gpa::session {

SnapshotFiles writeReplanSnapshot(const runtime::Runtime& runtime, const std::filesystem::path& dir,
                                  const std::string& stem) {
  const auto& inputs = runtime.lastReplanInputs();
  if (!inputs) throw std::runtime_error("no replan inputs");
  const planner::Planner& planner = runtime.planner();
  server::ReplanSnapshot s;
  // As given: the planner prepares it again (the radius allowance).
  s.config = runtime.config().planner;
  s.depth_camera = planner.depthCamera();
  s.fpv_camera = planner.fpvCamera();
  s.request = inputs->request;
  s.request.depth = &inputs->depth.image;
  s.time = inputs->t;
  s.window_center = planner.windowCenter(inputs->depth.pose);
  s.voxels = server::voxelStates(planner.grid().voxels(map::VoxelState::kFree),
                                 planner.grid().voxels(map::VoxelState::kOccupied),
                                 planner.grid().config().resolution);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error("cannot create the snapshot folder " + dir.string() + ": " +
                             ec.message());
  SnapshotFiles out{dir / (stem + ".json"), dir / (stem + "-depth.png"),
                    dir / (stem + "-voxels.gz")};
  try {
    server::writeDepthPng(out.depth.string(), inputs->depth.image);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("cannot write the depth PNG: ") + e.what());
  }
  try {
    server::writeVoxelStates(out.voxels.string(), s.voxels);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("cannot write the voxel states: ") + e.what());
  }
  std::ofstream file(out.problem);
  file << server::replanSnapshotJson(s, out.depth.filename().string(),
                                     out.voxels.filename().string())
       << "\n";
  if (!file) throw std::runtime_error("cannot write " + out.problem.string());
  return out;
}

Session::Snapshot saveReplanSnapshot(const Flight& f, const std::filesystem::path& snapshot_dir,
                                     long& count) {
  const auto& inputs = f.runtime->lastReplanInputs();
  if (!inputs) throw std::runtime_error("no replan inputs");
  const std::filesystem::path dir = snapshot_dir.empty()
                                        ? std::filesystem::temp_directory_path() / "gpa-snapshots"
                                        : snapshot_dir;
  char stem[96];
  std::snprintf(stem, sizeof stem, "replan-%llu-f%d-%.2f-%ld",
                static_cast<unsigned long long>(f.epoch_ns / 1000000ull), f.flight, inputs->t,
                ++count);
  const SnapshotFiles files = writeReplanSnapshot(*f.runtime, dir, stem);
  Session::Snapshot out;
  out.problem = files.problem;
  out.depth = files.depth;
  out.voxels = files.voxels;
  out.t = inputs->t;
  const auto& plan = f.runtime->lastPlan();
  out.status = plan ? planner::toString(plan->status) : "none";
  if (plan && plan->optimized) {
    out.pieces = server::trajectoryPiecesJson(plan->result.trajectory);
    out.local_target = plan->intent.target.point;
    out.path = plan->intent.path.path;
    out.iterations = plan->result.iterations;
    out.searched_legs = plan->searched_legs;
  }
  return out;
}

}  // namespace gpa::session
