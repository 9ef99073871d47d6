// BM_Optimize*: one whole optimisation (warm start, L-BFGS, post-check) on the test scenes of
// tests/common/scenes.hpp. Counters: solver iterations and cost evaluations per solve.
#include <benchmark/benchmark.h>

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

}  // namespace

BENCHMARK(BM_OptimizeStraightCorridor)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeSlalom)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeRandomSlalom)->Arg(101)->Arg(102)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeCornerVisibility)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeCornerNoVisibility)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OptimizeReplan5m)->Unit(benchmark::kMillisecond);
