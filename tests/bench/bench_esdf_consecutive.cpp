// BM_EsdfConsecutiveFrames: the full ESDF refresh on the local grids of consecutive replans of a
// closed-loop flight (tests/bench/data/consecutive: 16 replans in a row, forest seed 3; see
// tests/bench/data/README.md), and how much of the field each frame actually changes. Each grid
// is read as gpa-plan reads the snapshot and cut to the ESDF's box as the planner cuts it (two
// solid floor and ceiling layers); one iteration refreshes the next frame's field (the frames in
// order, round and round), on one thread, reusing its buffers as the planner does.
//
// Time: one refresh. Counters, over the frame-to-frame steps that need a refresh (a new depth
// frame changed the occupancy or moved the window; the fields are computed once, outside the
// timing loop):
//   refreshed_pct     such steps, of all;
//   voxels            the ESDF box's voxels (mean);
//   input_changed_pct occupancy bits that differ from the previous frame's, of the voxels both
//                     boxes hold;
//   changed_pct       field values that differ by more than 1e-6 m, of the voxels both boxes hold:
//                     what an incremental update must rewrite at the least;
//   entering_pct      voxels of the box that the previous box did not hold (the window moved):
//                     what it must compute afresh;
//   moved_pct         those in which the window moved.
// The figures bound what an incremental distance transform could save over the full refresh.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <exception>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "planner/map/esdf.hpp"
#include "server/offline/plan/replan_problem.hpp"

namespace {

using namespace gpa;

std::filesystem::path consecutiveDir() {
  return std::filesystem::path(GPA_BENCH_DATA_DIR) / "consecutive";
}

std::vector<map::BinaryOccupancy> readFrames() {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(consecutiveDir()))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());  // r<NNNN>: the replans' order
  std::vector<map::BinaryOccupancy> frames(files.size());
  for (std::size_t i = 0; i < files.size(); ++i)
    server::readReplanProblem(files[i])->planner->grid().extractOccupancy(frames[i], 2);
  return frames;
}

// The counters above for one step from `before` to `after`.
struct StepChange {
  double shared = 0, input_changed = 0, changed = 0, entering = 0;
  bool moved = false;
};

StepChange compare(const map::BinaryOccupancy& before, const map::Esdf& before_field,
                   const map::BinaryOccupancy& after, const map::Esdf& after_field) {
  StepChange c;
  const map::VoxelBox& b = after.box;
  c.moved = b.min_index != before.box.min_index || b.size != before.box.size;
  for (int z = 0; z < b.size.z(); ++z)
    for (int y = 0; y < b.size.y(); ++y)
      for (int x = 0; x < b.size.x(); ++x) {
        const Eigen::Vector3i g = b.min_index + Eigen::Vector3i(x, y, z);
        if (!before.box.contains(g)) {
          ++c.entering;
          continue;
        }
        ++c.shared;
        c.input_changed += after.occupied[b.linear({x, y, z})] !=
                           before.occupied[before.box.linear(g - before.box.min_index)];
        c.changed += std::abs(after_field.voxelDistance(g) - before_field.voxelDistance(g)) > 1e-6f;
      }
  return c;
}

void BM_EsdfConsecutiveFrames(benchmark::State& state) {
  std::vector<map::BinaryOccupancy> frames;
  try {
    frames = readFrames();
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  if (frames.size() < 2) {
    state.SkipWithError(("fewer than two snapshots in " + consecutiveDir().string()).c_str());
    return;
  }
  // The changes, from fields computed once.
  std::vector<std::unique_ptr<map::Esdf>> fields;
  double voxels = 0;
  for (const map::BinaryOccupancy& o : frames) {
    fields.push_back(std::make_unique<map::Esdf>());
    fields.back()->compute(o);
    voxels += static_cast<double>(o.box.count());
  }
  StepChange sum;
  int moved = 0, refreshed = 0;
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const StepChange c = compare(frames[i - 1], *fields[i - 1], frames[i], *fields[i]);
    if (c.input_changed == 0 && !c.moved) continue;  // no new frame: the planner keeps the field
    ++refreshed;
    sum.shared += c.shared;
    sum.input_changed += c.input_changed;
    sum.changed += c.changed;
    sum.entering += c.entering;
    moved += c.moved;
  }
  if (refreshed == 0) {
    state.SkipWithError("no two consecutive snapshots differ");
    return;
  }
  map::Esdf esdf;
  esdf.compute(frames.front());  // the buffers, warm
  std::size_t next = 0;
  for (auto _ : state) {
    const map::BinaryOccupancy& o = frames[next];
    esdf.compute(o);
    benchmark::DoNotOptimize(esdf.voxelDistance(o.box.min_index));
    next = (next + 1) % frames.size();
  }
  const auto steps = static_cast<double>(frames.size() - 1);
  state.counters["frames"] = static_cast<double>(frames.size());
  state.counters["voxels"] = voxels / static_cast<double>(frames.size());
  state.counters["input_changed_pct"] = 100.0 * sum.input_changed / sum.shared;
  state.counters["changed_pct"] = 100.0 * sum.changed / sum.shared;
  state.counters["entering_pct"] = 100.0 * sum.entering / (sum.shared + sum.entering);
  state.counters["moved_pct"] = 100.0 * moved / refreshed;
  state.counters["refreshed_pct"] = 100.0 * refreshed / steps;
}
BENCHMARK(BM_EsdfConsecutiveFrames)->Unit(benchmark::kMillisecond);

}  // namespace
