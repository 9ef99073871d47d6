// The gaze intent's hot paths. BM_GazeFilter: one sample added to a full window and the estimate
// read, on a seeded 120 Hz trace with ~1 degree noise, glances and blinks.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "planner/intent/gaze_filter.hpp"

namespace {

void BM_GazeFilter(benchmark::State& state) {
  std::mt19937 rng(17);
  std::normal_distribution<double> noise(0.0, 6.8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<gpa::intent::GazeSample> trace;
  Eigen::Vector2d target(320, 240);
  for (int i = 0; i < 4096; ++i) {
    if (i % 200 == 0) target = Eigen::Vector2d(640 * unit(rng), 480 * unit(rng));  // a new fixation
    const bool glance = i % 97 < 2, blink = i % 500 < 18;
    const Eigen::Vector2d p = glance ? Eigen::Vector2d(10, 10) : target;
    trace.push_back({i / 120.0, p + Eigen::Vector2d(noise(rng), noise(rng)), blink ? 0.1 : 0.95});
  }
  gpa::intent::GazeFilter filter;
  std::size_t i = 0;
  double t_offset = 0.0;
  for (auto _ : state) {
    if (i == trace.size()) {  // replay, later in time
      i = 0;
      t_offset += trace.back().t + 1.0;
    }
    gpa::intent::GazeSample s = trace[i++];
    s.t += t_offset;
    filter.add(s);
    benchmark::DoNotOptimize(filter.estimate(s.t));
  }
}

}  // namespace

BENCHMARK(BM_GazeFilter);
