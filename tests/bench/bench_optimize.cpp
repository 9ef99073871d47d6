// BM_Optimize*: one whole optimisation (warm start, L-BFGS, post-check) on the test scenes of
// tests/common/scenes.hpp. Counters: solver iterations and cost evaluations per solve.
#include <benchmark/benchmark.h>

#include <algorithm>

#include "common/scenes.hpp"

namespace {

void runScene(benchmark::State& state, const gpa::test::Scene& scene,
              const gpa::traj::OptimizerConfig& config = {}) {
  gpa::traj::TrajectoryOptimizer optimizer(config);
  const gpa::traj::OptimizationProblem problem = scene.bound();
  gpa::traj::OptimizationResult r;
  for (auto _ : state) {
    r = optimizer.optimize(problem);
    benchmark::DoNotOptimize(r.cost);
  }
  state.counters["solver_iterations"] = r.iterations;
  state.counters["evaluations"] = r.evaluations;
  state.counters["pieces"] = r.trajectory.pieceCount();
  state.counters["feasible"] = r.check.collision_free && r.check.within_limits ? 1 : 0;
  if (r.status == gpa::traj::OptimizerStatus::kInvalidInput) state.SkipWithError(r.message.c_str());
}

void BM_OptimizeStraightCorridor(benchmark::State& state) {
  runScene(state, gpa::test::straightCorridor(2.0));
}
void BM_OptimizeSlalom(benchmark::State& state) { runScene(state, gpa::test::slalom(2.0)); }
void BM_OptimizeRandomSlalom(benchmark::State& state) {
  runScene(state, gpa::test::randomSlalom(static_cast<unsigned>(state.range(0))));
}
void BM_OptimizeCornerVisibility(benchmark::State& state) {
  runScene(state, gpa::test::cornerWithTargetBehind());
}
void BM_OptimizeCornerNoVisibility(benchmark::State& state) {
  gpa::traj::OptimizerConfig config;
  config.weights.visibility = 0.0;
  runScene(state, gpa::test::cornerWithTargetBehind(), config);
}
// A replan-sized problem: 5 m horizon through two cylinders with a visibility target (the
// runtime's case; the paper reports about 5 ms on a DJI Manifold 2C).
void BM_OptimizeReplan5m(benchmark::State& state) {
  gpa::test::Scene scene;
  scene.field.cylinders.push_back({Eigen::Vector2d(2.0, 0.25), 0.35, 0.0, 3.0});
  scene.field.cylinders.push_back({Eigen::Vector2d(3.5, -0.45), 0.35, 0.0, 3.0});
  scene.problem.start = gpa::test::restAt({0, 0, 1});
  scene.problem.start.col(1) = Eigen::Vector3d(1.5, 0, 0);
  scene.problem.target = {5, 0, 1};
  scene.problem.visibility_target = scene.problem.target;
  scene.problem.desired_speed = 2.0;
  runScene(state, scene);
}

// Keeping the desired speed in clutter (planner/README.md, The optimiser): ten seeded 5-cylinder
// slaloms at 2 m/s, cruise speed (beyond 3 m from start and target) for J_s on/off (arg 0: weight)
// and J_t's weight (arg 1).
void BM_SpeedKeepingSlaloms(benchmark::State& state) {
  gpa::traj::OptimizerConfig config;
  config.weights.speed = static_cast<double>(state.range(0));
  config.weights.time = static_cast<double>(state.range(1));
  double sum = 0.0, min_speed = 1e9, min_clearance = 1e9;
  int n = 0;
  for (auto _ : state) {
    sum = 0.0;
    n = 0;
    for (unsigned seed = 101; seed <= 110; ++seed) {
      const gpa::test::Scene scene = gpa::test::randomSlalom(seed, 5);
      const gpa::traj::OptimizationProblem problem = scene.bound();
      const auto r = gpa::traj::TrajectoryOptimizer(config).optimize(problem);
      min_clearance = std::min(min_clearance, r.check.min_clearance);
      for (double t = 0.0; t <= r.trajectory.duration(); t += 0.01) {
        const Eigen::Vector3d p = r.trajectory.position(t);
        if ((p - problem.start.col(0)).norm() > 3.0 && (p - problem.target).norm() > 3.0) {
          const double v = r.trajectory.velocity(t).norm();
          sum += v;
          min_speed = std::min(min_speed, v);
          ++n;
        }
      }
    }
  }
  state.counters["cruise_mean"] = sum / std::max(n, 1);
  state.counters["cruise_min"] = min_speed;
  state.counters["min_clearance"] = min_clearance;
}

}  // namespace

BENCHMARK(BM_SpeedKeepingSlaloms)
    ->Args({0, 20})
    ->Args({1000, 20})
    ->Args({0, 100})
    ->Args({1000, 100})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeStraightCorridor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeSlalom)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeRandomSlalom)->Arg(101)->Arg(102)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeCornerVisibility)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeCornerNoVisibility)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeReplan5m)->Unit(benchmark::kMillisecond);
