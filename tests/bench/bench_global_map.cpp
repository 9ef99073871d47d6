// The global map's insertion of one depth frame: back-projection (pixel skip 2 of 640 x 480),
// PCL voxel-grid downsampling and OctoMap raycasting, into a map that already holds the scene
// (steady state). Its cost is why gpa-server feeds the global map at 2 Hz on its mapper thread,
// off the control thread (planner/README.md, The map).
#include <benchmark/benchmark.h>

#include "common/depth_raycast.hpp"
#include "planner/map/depth_points.hpp"
#include "planner/map/global/global_map.hpp"

namespace {

void BM_GlobalMapInsertScan(benchmark::State& state) {
  using namespace gpa;
  traj::AnalyticDistanceField world;
  world.boxes.push_back(
      {Eigen::Vector3d(4.0, -10, -1), Eigen::Vector3d(4.5, 10, 6)});  // a wall at 4 m
  const geometry::CameraModel camera;
  geometry::Pose pose;
  pose.position = Eigen::Vector3d(0.0, 0.0, 1.2);
  const std::vector<Eigen::Vector3f> points =
      map::depthToWorldPoints(test::renderDepth(world, camera, pose), camera, pose);
  const Eigen::Vector3d origin = (pose.worldFromBody() * camera.body_from_camera).translation();
  map::GlobalMap global;
  global.insertScan(points, origin);
  map::GlobalMap::InsertStats stats;
  for (auto _ : state) {
    stats = global.insertScan(points, origin);
    benchmark::DoNotOptimize(stats);
  }
  state.counters["input_points"] = static_cast<double>(stats.input_points);
  state.counters["inserted_points"] = static_cast<double>(stats.inserted_points);
}

}  // namespace

BENCHMARK(BM_GlobalMapInsertScan)->Unit(benchmark::kMillisecond);
