// BM_ReplanRecorded/<scenario>: the planner facade timed on real replans. The replan snapshots in
// tests/bench/data (gpa-eval --snapshots of closed-loop flights: tests/bench/data/README.md;
// GPA_REPLAN_SNAPSHOTS names another folder) are read as gpa-plan reads them, each into a planner
// holding the local grid as it was, and grouped by scenario (the file name up to its first '-').
// One iteration replans every snapshot of the group once, as the runtime does at a depth frame:
// the frame fused into the grid (the grid already holds it, so it changes little; the ESDF is
// refreshed as after any frame), then Planner::replan (ESDF refresh, intent, optimisation) on
// one thread. A first pass, untimed, warms every planner's buffers as a flying one's are.
//
// Time: manual, the mean over the group of the three stages' sum (the planner's own clocks).
// Counters over every replan of every iteration (nearest rank, ms): {esdf,intent,optimize,all}
// _{p50,p90,p99} (wall), cpu_{p50,p90,p99} (the three stages' CPU time on the thread), fusion_p50
// (the frame's fusion, before the replan), snapshots, failed_pct (replans whose optimisation found
// no safe trajectory) and evaluations (cost evaluations per optimisation, mean).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "server/offline/plan/replan_problem.hpp"

namespace {

using namespace gpa;

std::filesystem::path snapshotsDir() {
  if (const char* dir = std::getenv("GPA_REPLAN_SNAPSHOTS")) return dir;
  return GPA_BENCH_DATA_DIR;
}

double nearestRank(const std::vector<double>& sorted, double q) {
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(sorted.size())));
  return sorted[std::clamp<std::size_t>(rank, 1, sorted.size()) - 1];
}

planner::Plan replanAfterFrame(server::ReplanProblem& p, double* fusion_ms = nullptr) {
  const auto t0 = std::chrono::steady_clock::now();
  p.planner->integrateDepth(p.depth, p.request.depth_pose);
  if (fusion_ms)
    *fusion_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return p.planner->replan(p.request);
}

void replanRecorded(benchmark::State& state, const std::vector<std::filesystem::path>& files) {
  std::vector<std::unique_ptr<server::ReplanProblem>> problems;
  try {
    for (const std::filesystem::path& f : files) {
      problems.push_back(server::readReplanProblem(f));
      replanAfterFrame(*problems.back());  // the warm-up pass
    }
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  std::map<std::string, std::vector<double>> ms;
  long replans = 0, failed = 0, evaluations = 0;
  for (auto _ : state) {
    double sum = 0.0;
    for (auto& p : problems) {
      double fusion = 0.0;
      const planner::Plan plan = replanAfterFrame(*p, &fusion);
      const double all = plan.esdf_ms + plan.intent_ms + plan.optimize_ms;
      ms["esdf"].push_back(plan.esdf_ms);
      ms["intent"].push_back(plan.intent_ms);
      ms["optimize"].push_back(plan.optimize_ms);
      ms["all"].push_back(all);
      ms["cpu"].push_back(plan.esdf_cpu_ms + plan.intent_cpu_ms + plan.optimize_cpu_ms);
      ms["fusion"].push_back(fusion);
      sum += all;
      ++replans;
      failed += plan.status == planner::PlanStatus::kFailed;
      evaluations += plan.result.evaluations;
    }
    state.SetIterationTime(sum * 1e-3 / static_cast<double>(problems.size()));
  }
  for (auto& [stage, v] : ms) {
    std::sort(v.begin(), v.end());
    if (stage == "fusion") {
      state.counters["fusion_p50"] = nearestRank(v, 0.5);
      continue;
    }
    for (const auto& [name, q] : {std::pair{"p50", 0.5}, {"p90", 0.9}, {"p99", 0.99}})
      state.counters[stage + "_" + name] = nearestRank(v, q);
  }
  state.counters["snapshots"] = static_cast<double>(problems.size());
  state.counters["failed_pct"] = 100.0 * static_cast<double>(failed) / static_cast<double>(replans);
  state.counters["evaluations"] = static_cast<double>(evaluations) / static_cast<double>(replans);
}

// One benchmark per scenario, registered before benchmark_main runs them.
const bool registered = [] {
  std::map<std::string, std::vector<std::filesystem::path>> groups;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(snapshotsDir(), ec)) {
    if (e.path().extension() != ".json") continue;
    const std::string stem = e.path().stem().string();
    groups[stem.substr(0, stem.find('-'))].push_back(e.path());
  }
  for (auto& [scenario, files] : groups) {
    std::sort(files.begin(), files.end());
    benchmark::RegisterBenchmark(("BM_ReplanRecorded/" + scenario).c_str(),
                                 [files](benchmark::State& s) { replanRecorded(s, files); })
        ->UseManualTime()
        ->Unit(benchmark::kMillisecond)
        ->Iterations(10);
  }
  return true;
}();

}  // namespace
