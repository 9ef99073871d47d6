// The gaze intent's hot paths.
// BM_GazeFilter: one sample added to a full window and the estimate read, on a seeded 120 Hz
//   trace with ~1 degree noise, glances and blinks.
// BM_TopologicalPath/<scene>: Algorithm 1 and the waypoints on a 640 x 480 depth image of the
//   test scenes (tests/common/intent_scenes.hpp), ray cast, with 5 % holes, noise and speckle:
//   0 gaze through the gap (stops at c_m2), 1 beside both pillars (no c_m2: the whole image is
//   searched), 2 on a pillar, 3 through a ring before a wall, 4 a forest of 12 seeded pillars.
//   Counters: clusters in C, samples visited. Budget: tests/README.md, Benchmark budgets.
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "common/intent_scenes.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "planner/intent/topological_path.hpp"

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

struct TopologyScene {
  gpa::geometry::DepthImage depth;
  Eigen::Vector2d g_D;
};

TopologyScene topologyScene(int which) {
  namespace t = gpa::test;
  const gpa::geometry::CameraModel cam;
  const gpa::geometry::Pose pose = t::poseAt(t::kDronePosition);
  gpa::traj::AnalyticDistanceField world;
  Eigen::Vector3d look(3.0, 0.0, 1.0);
  switch (which) {
    case 0:
      world = t::twoPillars();
      break;
    case 1:
      world = t::twoPillars();
      look = {3.0, 1.5, 1.0};
      break;
    case 2:
      world = t::twoPillars();
      look = {t::kLeftPillar.x() - t::kPillarRadius, t::kLeftPillar.y(), 1.0};
      break;
    case 3:
      world = t::ring(true);
      look = t::kRingCenter;
      break;
    default: {
      world = t::emptyScene();
      std::mt19937 rng(5);
      std::uniform_real_distribution<double> x(1.5, 4.5), y(-3.0, 3.0), r(0.1, 0.3);
      for (int i = 0; i < 12; ++i)
        world.cylinders.push_back({Eigen::Vector2d(x(rng), y(rng)), r(rng), 0.0, 3.0});
    }
  }
  TopologyScene s{t::renderDepth(world, cam, pose), t::pixelOf(look, cam, pose)};
  t::corruptDepth(s.depth, 11, 0.05, 0.005, 0.005);
  return s;
}

void BM_TopologicalPath(benchmark::State& state) {
  const TopologyScene scene = topologyScene(static_cast<int>(state.range(0)));
  const gpa::geometry::CameraModel cam;
  const gpa::geometry::Pose pose = gpa::test::poseAt(gpa::test::kDronePosition);
  gpa::intent::TopologicalPathGenerator generator;
  const Eigen::Vector3d gaze_point = pose.position + Eigen::Vector3d(4.5, 0, 0);
  std::size_t clusters = 0;
  int visited = 0;
  for (auto _ : state) {
    const gpa::intent::TopologyClusters& c = generator.generate(scene.depth, cam, pose, scene.g_D);
    const gpa::intent::TopologicalPath path =
        gpa::intent::topologicalPath(c.clusters, pose.position, gaze_point, gaze_point, 0.3);
    benchmark::DoNotOptimize(path.path.data());
    clusters = c.clusters.size();
    visited = c.visited;
  }
  state.counters["clusters"] = static_cast<double>(clusters);
  state.counters["visited"] = visited;
}

}  // namespace

BENCHMARK(BM_GazeFilter);
BENCHMARK(BM_TopologicalPath)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);
