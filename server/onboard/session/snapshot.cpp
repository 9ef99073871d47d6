#include "server/onboard/session/snapshot.hpp"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

#include "server/files/map_files.hpp"
#include "server/files/replan_snapshot.hpp"

namespace gpa::session {

Session::Snapshot saveReplanSnapshot(const Flight& f, const std::filesystem::path& snapshot_dir,
                                     long& count) {
  const auto& inputs = f.runtime->lastReplanInputs();
  if (!inputs) throw std::runtime_error("no replan inputs");
  const planner::Planner& planner = f.runtime->planner();
  server::ReplanSnapshot s;
  // As given: the planner prepares it again (the radius allowance).
  s.config = f.runtime->config().planner;
  s.depth_camera = planner.depthCamera();
  s.fpv_camera = planner.fpvCamera();
  s.request = inputs->request;
  s.request.depth = &inputs->depth.image;
  s.time = inputs->t;
  s.window_center = planner.windowCenter(inputs->depth.pose);
  s.occupied = planner.grid().voxels(map::VoxelState::kOccupied);
  s.free = planner.grid().voxels(map::VoxelState::kFree);
  const std::filesystem::path dir = snapshot_dir.empty()
                                        ? std::filesystem::temp_directory_path() / "gpa-snapshots"
                                        : snapshot_dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error("cannot create the snapshot folder " + dir.string() + ": " +
                             ec.message());
  char stem[96];
  std::snprintf(stem, sizeof stem, "replan-%llu-f%d-%.2f-%ld",
                static_cast<unsigned long long>(f.epoch_ns / 1000000ull), f.flight, inputs->t,
                ++count);
  Session::Snapshot out;
  out.problem = dir / (std::string(stem) + ".json");
  out.depth = dir / (std::string(stem) + "-depth.png");
  try {
    server::writeDepthPng(out.depth.string(), inputs->depth.image);
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("cannot write the depth PNG: ") + e.what());
  }
  std::ofstream file(out.problem);
  file << server::replanSnapshotJson(s, out.depth.filename().string()) << "\n";
  if (!file) throw std::runtime_error("cannot write " + out.problem.string());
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
