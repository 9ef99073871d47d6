// A replan snapshot: the replan the flight's runtime has just run, saved as gpa-plan's replan
// problem (server/offline/plan: a JSON file and its 16-bit depth PNG, the very image the planner
// saw) with what the planner made of it.
#pragma once

#include <filesystem>
#include <string>

#include "server/onboard/session/flight.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {

// The files of the runtime's last replan: <dir>/<stem>.json (the problem), <dir>/<stem>-depth.png
// (its depth frame) and <dir>/<stem>-voxels.gz (the local grid), `dir` made if need be. Throws
// std::runtime_error when the runtime has no replan yet or a file cannot be written. The runtime's
// thread.
struct SnapshotFiles {
  std::filesystem::path problem, depth, voxels;
};
SnapshotFiles writeReplanSnapshot(const runtime::Runtime& runtime, const std::filesystem::path& dir,
                                  const std::string& stem);

// Writes the files into `dir` (empty: <temp>/gpa-snapshots), named after the flight's start, its
// number, the replan's time and the session's count of snapshots named, `count`, which it
// increments. Throws as writeReplanSnapshot. Control thread.
Session::Snapshot saveReplanSnapshot(const Flight& f, const std::filesystem::path& dir,
                                     long& count);

}  // namespace gpa::session
