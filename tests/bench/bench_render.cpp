// The simulator's CPU renderers. BM_RenderFrames/<threads>: one 640 x 480 depth frame and one
// 640 x 480 FPV frame of a seeded forest (60 x 20 m, 0.625 pillars per m^2, the paper's
// speed-keeping benchmark density) from its edge, looking along it. Counter: ms per frame pair;
// 33 ms is one 30 Hz frame.
#include <benchmark/benchmark.h>

#include <random>
#include <string>

#include "bench/forest_world.hpp"
#include "common/poses.hpp"
#include "hardware/sim/renderer.hpp"

namespace {

void BM_RenderFrames(benchmark::State& state) {
  const gpa::sim::World w = gpa::bench::forest();
  const gpa::geometry::CameraModel cam;
  const gpa::geometry::Pose pose = gpa::test::poseAt({0.0, 0.0, 1.0}, 0.1);
  gpa::sim::RenderConfig config;
  config.threads = static_cast<int>(state.range(0));
  gpa::sim::DepthNoise noise;
  noise.sigma_1m = 0.005;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    const auto depth = gpa::sim::renderDepth(w, cam, pose, noise, ++seed, config);
    const auto fpv = gpa::sim::renderFpv(w, cam, pose, {}, config);
    benchmark::DoNotOptimize(depth.depth.data());
    benchmark::DoNotOptimize(fpv.rgb.data());
  }
}

// One frame's primary rays (640 x 480, the default camera at the same pose, FPV range) without
// the shading: BM_RayCast/0 through World::raycast (the grid walk), /1 through a ViewRays built
// per frame (its build included). Items: rays.
void BM_RayCast(benchmark::State& state) {
  const gpa::sim::World w = gpa::bench::forest();
  const gpa::geometry::CameraModel cam;
  const Eigen::Isometry3d world_from_camera =
      gpa::test::poseAt({0.0, 0.0, 1.0}, 0.1).worldFromBody() * cam.body_from_camera;
  const Eigen::Matrix3d R = world_from_camera.linear();
  const Eigen::Vector3d o = world_from_camera.translation();
  const auto& k = cam.intrinsics;
  const bool view = state.range(0) == 1;
  int hits = 0;
  for (auto _ : state) {
    gpa::sim::ViewRays rays;
    if (view) rays.build(w, o, R, k, 200.0);
    for (int v = 0; v < k.height; ++v)
      for (int u = 0; u < k.width; ++u) {
        const Eigen::Vector3d d = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        hits += (view ? rays.raycast(d, 200.0) : w.raycast(o, d, 200.0)).hit;
      }
  }
  benchmark::DoNotOptimize(hits);
  state.SetItemsProcessed(state.iterations() * k.width * k.height);  // rays per second
}

}  // namespace

BENCHMARK(BM_RayCast)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderFrames)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
