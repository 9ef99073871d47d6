// A replan snapshot: the replan the flight's runtime has just run, saved as gpa-plan's replan
// problem (server/offline/plan: a JSON file and its 16-bit depth PNG, the very image the planner
// saw) with what the planner made of it.
#pragma once

#include <filesystem>

#include "server/onboard/session/flight.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {

// Writes the files into `dir` (made if need be; empty: <temp>/gpa-snapshots), named after the
// flight's start, its number, the replan's time and the session's count of snapshots named,
// `count`, which it increments. Throws std::runtime_error when the flight has no replan yet or
// a file cannot be written. Control thread.
Session::Snapshot saveReplanSnapshot(const Flight& f, const std::filesystem::path& dir,
                                     long& count);

}  // namespace gpa::session
