// ESDF refresh of the default local window (100 x 100 x 40 voxels, 10 x 10 x 4 m at 0.1 m) on a
// surface scene (tests/common/occupancy_scenes.hpp: floor, wall, pillars as thin shells), against
// octomap's DynamicEDT3D computing the same grid from scratch. Counters:
//   max_abs_err_m            our field against brute force on every voxel of the box (budget 1e-4);
//   max_abs_diff_vs_exact_m  DynamicEDT3D's unsigned field against the exact unsigned one
//                            (informational: its propagation is not exact everywhere).
// The brute force runs once per process (a few seconds), outside every timing loop.
// BM_EsdfEvaluate: the cost of one query (trilinear value and gradient).
#include <benchmark/benchmark.h>
#include <dynamicEDT3D/dynamicEDT3D.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "common/occupancy_scenes.hpp"
#include "planner/map/esdf.hpp"

namespace {

const gpa::map::BinaryOccupancy& scene() {
  static const gpa::map::BinaryOccupancy s = gpa::test::surfaceScene();
  return s;
}

// Brute force over boundary voxels only (see boundaryBruteForceSignedDistance): the nearest
// occupied voxel to a free voxel always has a free 6-neighbour, since one step from it towards
// the query strictly decreases the distance (and vice versa for the negative side), so the exact
// value of every voxel is a minimum over the other class's boundary voxels.
const std::vector<float>& exact() {
  static const std::vector<float> d = gpa::test::boundaryBruteForceSignedDistance(scene());
  return d;
}

void BM_EsdfRefresh(benchmark::State& state) {
  const gpa::map::BinaryOccupancy& occupancy = scene();
  gpa::map::Esdf esdf;
  esdf.compute(occupancy);  // first call sizes the buffers; the steady refresh allocates nothing
  for (auto _ : state) {
    esdf.compute(occupancy);
    benchmark::ClobberMemory();
  }
  const std::vector<float>& truth = exact();
  const gpa::map::VoxelBox& box = occupancy.box;
  double err = 0.0;
  for (int z = 0; z < box.size.z(); ++z)
    for (int y = 0; y < box.size.y(); ++y)
      for (int x = 0; x < box.size.x(); ++x) {
        const Eigen::Vector3i local(x, y, z);
        err = std::max(err, std::abs(double{esdf.voxelDistance(box.min_index + local)} -
                                     truth[box.linear(local)]));
      }
  state.counters["max_abs_err_m"] = err;
  state.counters["voxels"] = static_cast<double>(box.count());
}
BENCHMARK(BM_EsdfRefresh)->Unit(benchmark::kMillisecond);

// One query of the field (the penalties' hot path: J_vis calls it ~20 times per constraint
// point). The 4096 points are a seeded random walk in 5 cm steps, as along a trajectory or a line
// of sight, kept within 0.5 m of the window, so some are outside it.
void BM_EsdfEvaluate(benchmark::State& state) {
  gpa::map::Esdf esdf;
  esdf.compute(scene());
  const gpa::map::VoxelBox& box = scene().box;
  const Eigen::Vector3d lo = box.minCorner() - Eigen::Vector3d::Constant(0.5);
  const Eigen::Vector3d hi = box.maxCorner() + Eigen::Vector3d::Constant(0.5);
  std::mt19937 rng(5u);
  std::normal_distribution<double> step(0.0, 0.05 / std::sqrt(3.0));
  std::vector<Eigen::Vector3d> points(4096);
  Eigen::Vector3d p = 0.5 * (box.minCorner() + box.maxCorner());
  for (auto& q : points) {
    p = (p + Eigen::Vector3d(step(rng), step(rng), step(rng))).cwiseMax(lo).cwiseMin(hi);
    q = p;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const gpa::traj::DistanceSample s = esdf.evaluate(points[i++ & 4095], 0.0);
    benchmark::DoNotOptimize(s);
  }
}
BENCHMARK(BM_EsdfEvaluate);

// DynamicEDT3D (Lau, Sprunk, Burgard) from scratch on the same grid: its bool*** input, which it
// owns and frees, then initializeMap + update. It computes the unsigned distance to occupied
// cells only, one sign where Esdf::compute gives both; maxdist_squared covers the whole box, so
// nothing is truncated.
void BM_DynamicEdt3dReference(benchmark::State& state) {
  const gpa::map::BinaryOccupancy& occupancy = scene();
  const gpa::map::VoxelBox& box = occupancy.box;
  const int nx = box.size.x(), ny = box.size.y(), nz = box.size.z();
  auto gridMap = [&] {
    bool*** g = new bool**[nx];
    for (int x = 0; x < nx; ++x) {
      g[x] = new bool*[ny];
      for (int y = 0; y < ny; ++y) {
        g[x][y] = new bool[nz];
        for (int z = 0; z < nz; ++z) g[x][y][z] = occupancy.occupied[box.linear({x, y, z})] != 0;
      }
    }
    return g;
  };
  const int max_squared = nx * nx + ny * ny + nz * nz + 1;
  for (auto _ : state) {
    DynamicEDT3D edt(max_squared);
    edt.initializeMap(nx, ny, nz, gridMap());
    edt.update(true);
    benchmark::DoNotOptimize(edt.getDistance(nx / 2, ny / 2, nz / 2));
  }
  DynamicEDT3D edt(max_squared);
  edt.initializeMap(nx, ny, nz, gridMap());
  edt.update(true);
  const std::vector<float>& truth = exact();
  double diff = 0.0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        const std::size_t i = box.linear({x, y, z});
        const double unsigned_exact = occupancy.occupied[i] ? 0.0 : double{truth[i]};
        diff = std::max(diff, std::abs(box.resolution * edt.getDistance(x, y, z) - unsigned_exact));
      }
  state.counters["max_abs_diff_vs_exact_m"] = diff;
}
BENCHMARK(BM_DynamicEdt3dReference)->Unit(benchmark::kMillisecond);

}  // namespace
