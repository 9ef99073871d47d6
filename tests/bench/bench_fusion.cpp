// Depth fusion of one 640 x 480 frame into the default local grid (10 x 10 x 4 m at 0.1 m):
// BM_DepthFusion (the product's raycasting: early stop, shared end voxels skipped) against
// BM_DepthFusionNaive (every ray marched to the camera), on a scene of a wall at 4.5 m, six pillars
// and a floor (fusionScene below). The same frame is fused again
// at every iteration, as a hovering drone would. Counters: rays, voxels traversed and updated.
#include <benchmark/benchmark.h>

#include "common/depth_raycast.hpp"
#include "planner/map/occupancy_grid.hpp"

namespace {

using namespace gpa;

traj::AnalyticDistanceField fusionScene() {
  traj::AnalyticDistanceField w;
  w.boxes.push_back({Eigen::Vector3d(4.5, -10, -1), Eigen::Vector3d(5.0, 10, 6)});  // wall
  w.boxes.push_back({Eigen::Vector3d(-5, -10, -1), Eigen::Vector3d(10, 10, 0)});    // floor
  const double pillars[][2] = {{1.5, 0.6}, {2.2, -1.1}, {3.0, 0.2},
                               {3.6, 1.8}, {2.6, 2.4},  {1.2, -2.0}};
  for (const auto& p : pillars) w.cylinders.push_back({Eigen::Vector2d(p[0], p[1]), 0.2, 0.0, 4.0});
  return w;
}

void runFusion(benchmark::State& state, const map::LocalGridConfig& config) {
  const geometry::CameraModel camera;
  geometry::Pose pose;
  pose.position = Eigen::Vector3d(0.0, 0.0, 1.2);
  const geometry::DepthImage depth = test::renderDepth(fusionScene(), camera, pose);
  map::LocalOccupancyGrid grid(config);
  grid.moveTo(pose.position);
  map::IntegrationStats stats;
  for (auto _ : state) {
    stats = grid.integrate(depth, camera, pose);
    benchmark::DoNotOptimize(stats);
  }
  state.counters["rays"] = static_cast<double>(stats.rays);
  state.counters["voxels_traversed"] = static_cast<double>(stats.voxels_traversed);
  state.counters["voxels_updated"] = static_cast<double>(stats.voxels_updated);
}

void BM_DepthFusion(benchmark::State& state) { runFusion(state, map::LocalGridConfig{}); }

void BM_DepthFusionNaive(benchmark::State& state) {
  map::LocalGridConfig naive;
  naive.early_stop_run = 0;
  naive.skip_shared_end_voxels = false;
  runFusion(state, naive);
}

// The early-stop run length (1: EGO-Planner's rule, stop at the first visited voxel), for the
// comparison in planner/README.md (The map); the counters show how many voxels each clears.
void BM_DepthFusionStopRun(benchmark::State& state) {
  map::LocalGridConfig c;
  c.early_stop_run = static_cast<int>(state.range(0));
  runFusion(state, c);
}

}  // namespace

BENCHMARK(BM_DepthFusion)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthFusionNaive)->Unit(benchmark::kMillisecond);
// Without surface thickening.
void BM_DepthFusionThin(benchmark::State& state) {
  map::LocalGridConfig c;
  c.surface_thickness = 0.0;
  runFusion(state, c);
}

BENCHMARK(BM_DepthFusionThin)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthFusionStopRun)
    ->Arg(1)
    ->Arg(2)
    ->Arg(3)
    ->Arg(4)
    ->Arg(6)
    ->Unit(benchmark::kMillisecond);

// Moving the window by one voxel (as the drone crosses a voxel face, every ~50 ms at 2 m/s) with
// a fused scene in it: the slab that leaves is forgotten, the one that enters gets its inflation.
void BM_GridMoveOneVoxel(benchmark::State& state) {
  const geometry::CameraModel camera;
  geometry::Pose pose;
  pose.position = Eigen::Vector3d(0.0, 0.0, 1.2);
  map::LocalOccupancyGrid grid;
  grid.moveTo(pose.position);
  grid.integrate(test::renderDepth(fusionScene(), camera, pose), camera, pose);
  double x = 0.0;
  for (auto _ : state) {
    x = x > 0.0 ? 0.0 : 0.1;  // back and forth across one face
    grid.moveTo(Eigen::Vector3d(x, 0.0, 1.2));
  }
}
BENCHMARK(BM_GridMoveOneVoxel)->Unit(benchmark::kMicrosecond);
