// Esdf (planner/map/esdf.hpp): the exact transform against brute force on every voxel, the
// special boxes, trilinear interpolation and its gradient against finite differences, the
// out-of-box lower bound, buffer reuse across box sizes and world-anchored indexing.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "common/finite_difference.hpp"
#include "common/occupancy_scenes.hpp"
#include "planner/map/esdf.hpp"

namespace {

using gpa::map::BinaryOccupancy;
using gpa::map::Esdf;
using gpa::map::VoxelBox;
using gpa::traj::kFreeSpaceDistance;

VoxelBox makeBox(const Eigen::Vector3i& size,
                 const Eigen::Vector3i& min_index = Eigen::Vector3i::Zero(),
                 double resolution = 0.1) {
  VoxelBox b;
  b.min_index = min_index;
  b.size = size;
  b.resolution = resolution;
  return b;
}

Eigen::Vector3i globalIndex(const VoxelBox& box, int x, int y, int z) {
  return box.min_index + Eigen::Vector3i(x, y, z);
}

// Every voxel's value against the naive brute force (and the boundary-restricted one the
// benchmark uses, which must agree with it), 1e-5 m.
void expectExact(const Esdf& esdf, const BinaryOccupancy& o, const std::string& what) {
  const std::vector<double> truth = gpa::test::bruteForceSignedDistance(o);
  const std::vector<float> boundary = gpa::test::boundaryBruteForceSignedDistance(o);
  const VoxelBox& box = o.box;
  int wrong = 0;
  for (int z = 0; z < box.size.z(); ++z)
    for (int y = 0; y < box.size.y(); ++y)
      for (int x = 0; x < box.size.x(); ++x) {
        const std::size_t i = box.linear({x, y, z});
        const double tol = std::abs(truth[i]) > 10.0 ? 1e-4 : 1e-5;  // float ulp of ~1e3 is 6e-5
        const float d = esdf.voxelDistance(globalIndex(box, x, y, z));
        if (std::abs(d - truth[i]) > tol || std::abs(boundary[i] - truth[i]) > tol) {
          if (++wrong <= 5)
            ADD_FAILURE() << what << ": voxel (" << x << ", " << y << ", " << z << ") occupied "
                          << int(o.occupied[i]) << ": esdf " << d << ", boundary brute force "
                          << boundary[i] << ", brute force " << truth[i];
        }
      }
  EXPECT_EQ(wrong, 0) << what;
}

struct GridCase {
  Eigen::Vector3i size;
  double density;
  unsigned seed;
};

class EsdfRandomGrid : public ::testing::TestWithParam<GridCase> {};

TEST_P(EsdfRandomGrid, MatchesBruteForceOnEveryVoxel) {
  const GridCase c = GetParam();
  const BinaryOccupancy o =
      gpa::test::randomOccupancy(makeBox(c.size, {-3, 2, -1}), c.density, c.seed);
  Esdf esdf;
  esdf.compute(o);
  ASSERT_FALSE(esdf.empty());
  expectExact(esdf, o, "random grid");
}

INSTANTIATE_TEST_SUITE_P(
    Grids, EsdfRandomGrid,
    ::testing::Values(GridCase{{7, 5, 3}, 0.1, 1u}, GridCase{{16, 11, 7}, 0.02, 2u},
                      GridCase{{16, 11, 7}, 0.3, 3u}, GridCase{{20, 18, 9}, 0.05, 4u},
                      GridCase{{20, 18, 9}, 0.6, 5u}, GridCase{{13, 17, 8}, 0.95, 6u},
                      GridCase{{1, 23, 9}, 0.1, 7u}, GridCase{{19, 1, 11}, 0.2, 8u},
                      GridCase{{14, 12, 1}, 0.1, 9u}, GridCase{{40, 1, 1}, 0.08, 10u},
                      GridCase{{1, 1, 37}, 0.5, 11u}, GridCase{{1, 1, 1}, 0.5, 12u},
                      GridCase{{2, 2, 2}, 0.4, 13u}, GridCase{{31, 3, 2}, 0.01, 14u}));

// The field split into shares (Workers, here run one after the other in reverse, and on real
// threads) equals the one computed on the caller's thread, voxel for voxel, for share counts that
// do and do not divide the slabs and the column blocks.
TEST(Esdf, SplitIntoSharesGivesTheSameField) {
  const BinaryOccupancy o =
      gpa::test::randomOccupancy(makeBox({45, 38, 13}, {-7, 4, -2}), 0.03, 77u);
  Esdf serial;
  serial.compute(o);
  expectExact(serial, o, "serial");
  for (const int count : {2, 3, 5, 16, 40}) {
    Esdf split;
    int calls = 0;
    gpa::map::Workers reversed{count, [&](int n, const std::function<void(int)>& work) {
                                 ++calls;
                                 for (int k = n - 1; k >= 0; --k) work(k);
                               }};
    split.compute(o, reversed);
    EXPECT_EQ(calls, 3) << count;  // the slab passes, the column passes, the metres
    Esdf threaded;
    threaded.compute(o, gpa::map::Workers{count, [](int n, const std::function<void(int)>& work) {
                                            std::vector<std::thread> t;
                                            for (int k = 1; k < n; ++k) t.emplace_back(work, k);
                                            work(0);
                                            for (std::thread& h : t) h.join();
                                          }});
    int differ = 0;
    for (int z = 0; z < o.box.size.z(); ++z)
      for (int y = 0; y < o.box.size.y(); ++y)
        for (int x = 0; x < o.box.size.x(); ++x) {
          const Eigen::Vector3i g = globalIndex(o.box, x, y, z);
          differ += split.voxelDistance(g) != serial.voxelDistance(g);
          differ += threaded.voxelDistance(g) != serial.voxelDistance(g);
        }
    EXPECT_EQ(differ, 0) << count << " shares";
  }
}

// Distances well beyond the 8 voxels of esdf.cpp's search, so the lines go to the envelope (and
// back): a few scattered voxels in a larger box, and a solid block beside a thin wall.
TEST(Esdf, SparseAndSolidBoxesMatchBruteForce) {
  const VoxelBox box = makeBox({48, 40, 12}, {-20, -20, 0});
  BinaryOccupancy sparse = gpa::test::emptyOccupancy(box);
  std::mt19937 rng(91u);
  for (int k = 0; k < 6; ++k)
    sparse.occupied[box.linear({std::uniform_int_distribution<int>(0, 47)(rng),
                                std::uniform_int_distribution<int>(0, 39)(rng),
                                std::uniform_int_distribution<int>(0, 11)(rng)})] = 1;
  BinaryOccupancy solid = gpa::test::emptyOccupancy(box);
  for (int z = 0; z < 12; ++z)
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 48; ++x)
        if ((x >= 4 && x < 28 && y >= 6 && y < 30 && z < 10) || x == 40)
          solid.occupied[box.linear({x, y, z})] = 1;
  Esdf esdf;
  esdf.compute(sparse);
  expectExact(esdf, sparse, "sparse");
  esdf.compute(solid);
  expectExact(esdf, solid, "solid block");
  // deep inside the block: the nearest free voxel is 6 above (the box floor has none below)
  EXPECT_NEAR(esdf.voxelDistance(box.min_index + Eigen::Vector3i(15, 17, 4)), 0.1 - 0.6, 1e-6);
}

TEST(Esdf, EmptyBoxIsFreeSpaceEverywhere) {
  const BinaryOccupancy o = gpa::test::emptyOccupancy(makeBox({6, 4, 3}, {-2, -2, 0}));
  Esdf esdf;
  esdf.compute(o);
  for (int z = 0; z < 3; ++z)
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 6; ++x)
        EXPECT_EQ(esdf.voxelDistance(globalIndex(o.box, x, y, z)),
                  static_cast<float>(kFreeSpaceDistance));
  const auto in = esdf.evaluate({0.03, -0.07, 0.21}, 0.0);
  EXPECT_TRUE(in.in_domain);
  EXPECT_FLOAT_EQ(in.distance, kFreeSpaceDistance);
  EXPECT_TRUE(in.gradient.isZero());
  // outside, 2 m above the top face: max(e, d(c) - e) = 1e3 - 2
  const auto out = esdf.evaluate({0.03, -0.07, 2.3}, 0.0);
  EXPECT_FALSE(out.in_domain);
  EXPECT_NEAR(out.distance, kFreeSpaceDistance - 2.0, 1e-3);
  EXPECT_NEAR(out.gradient.z(), -1.0, 1e-12);
}

TEST(Esdf, AllOccupiedBoxIsDeepInsideEverywhere) {
  BinaryOccupancy o = gpa::test::emptyOccupancy(makeBox({5, 3, 4}, {1, 1, 1}, 0.2));
  std::fill(o.occupied.begin(), o.occupied.end(), 1);
  Esdf esdf;
  esdf.compute(o);
  for (int z = 0; z < 4; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 5; ++x)
        EXPECT_EQ(esdf.voxelDistance(globalIndex(o.box, x, y, z)),
                  static_cast<float>(0.2 - kFreeSpaceDistance));
  EXPECT_FLOAT_EQ(esdf.evaluate({0.7, 0.5, 0.6}, 0.0).distance, 0.2 - kFreeSpaceDistance);
  // outside: the box's obstacles are at least e away
  const auto out = esdf.evaluate({0.7, 0.5, -0.4}, 0.0);
  EXPECT_FALSE(out.in_domain);
  EXPECT_NEAR(out.distance, 0.6, 1e-12);
}

TEST(Esdf, SingleOccupiedAndSingleFreeVoxel) {
  const VoxelBox box = makeBox({9, 7, 5});
  const Eigen::Vector3i site(3, 5, 1);
  BinaryOccupancy o = gpa::test::emptyOccupancy(box);
  o.occupied[box.linear(site)] = 1;
  BinaryOccupancy inverse = o;
  for (auto& v : inverse.occupied) v = v ? 0 : 1;
  Esdf esdf, inv;
  esdf.compute(o);
  inv.compute(inverse);
  for (int z = 0; z < 5; ++z)
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 9; ++x) {
        const double dist = 0.1 * (Eigen::Vector3i(x, y, z) - site).cast<double>().norm();
        const Eigen::Vector3i g(x, y, z);
        if (g == site) {
          EXPECT_NEAR(esdf.voxelDistance(g), 0.0, 1e-6);  // r - (distance 1 voxel to free)
          EXPECT_NEAR(inv.voxelDistance(g), 0.1, 1e-6);   // the free voxel, 1 voxel from occupied
        } else {
          EXPECT_NEAR(esdf.voxelDistance(g), dist, 1e-6);
          EXPECT_NEAR(inv.voxelDistance(g), 0.1 - dist, 1e-6);
        }
      }
}

TEST(Esdf, NotComputedOrZeroSizedBoxIsFreeSpaceOutOfDomain) {
  Esdf esdf;
  EXPECT_TRUE(esdf.empty());
  auto s = esdf.evaluate({1, 2, 3}, 0.0);
  EXPECT_FALSE(s.in_domain);
  EXPECT_EQ(s.distance, kFreeSpaceDistance);
  EXPECT_FALSE(esdf.timeVarying());
  esdf.compute(gpa::test::emptyOccupancy(makeBox({4, 0, 3})));
  EXPECT_TRUE(esdf.empty());
  s = esdf.evaluate({0, 0, 0}, 0.0);
  EXPECT_FALSE(s.in_domain);
  EXPECT_EQ(s.distance, kFreeSpaceDistance);
}

TEST(Esdf, TrilinearEqualsVoxelValuesAtCentres) {
  const BinaryOccupancy o =
      gpa::test::randomOccupancy(makeBox({12, 9, 6}, {-5, -4, 2}, 0.15), 0.15, 21u);
  Esdf esdf;
  esdf.compute(o);
  for (int z = 0; z < 6; ++z)
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 12; ++x) {
        const Eigen::Vector3i g = globalIndex(o.box, x, y, z);
        const auto s = esdf.evaluate(gpa::map::voxelCenter(g, 0.15), 3.0);
        EXPECT_TRUE(s.in_domain);
        EXPECT_EQ(s.rate, 0.0);
        EXPECT_NEAR(s.distance, esdf.voxelDistance(g), 1e-6) << x << " " << y << " " << z;
      }
}

// Points inside the box whose every coordinate lies in [0.1, 0.9] of a cell between centres, or
// within the half voxel next to a face (where that coordinate is clamped and the component is 0):
// away from the kinks of the interpolant, where central differences see one polynomial.
Eigen::Vector3d smoothInteriorPoint(const VoxelBox& box, std::mt19937& rng) {
  std::uniform_real_distribution<double> frac(0.1, 0.9), unit(0.0, 1.0);
  Eigen::Vector3d u;
  for (int a = 0; a < 3; ++a) {
    const int n = box.size[a];
    const double pick = unit(rng);
    if (n == 1 || pick < 0.1)
      u[a] = 0.1 + 0.3 * frac(rng);  // half voxel at the low face (voxel units)
    else if (pick < 0.2)
      u[a] = n - 0.1 - 0.3 * frac(rng);  // half voxel at the high face
    else
      u[a] = 0.5 + std::uniform_int_distribution<int>(0, n - 2)(rng) + frac(rng);
  }
  return box.minCorner() + u * box.resolution;
}

void expectGradientMatchesFd(const Esdf& esdf, const Eigen::Vector3d& p, double tol = 1e-6) {
  const auto s = esdf.evaluate(p, 0.0);
  auto f = [&](const Eigen::VectorXd& x) { return esdf.evaluate(x, 0.0).distance; };
  for (int a = 0; a < 3; ++a) {
    const double fd = gpa::test::centralDifference(f, p, a, 1e-5);
    EXPECT_LT(gpa::test::relativeError(s.gradient[a], fd, 1e-2), tol)
        << "axis " << a << " at " << p.transpose() << ": analytic " << s.gradient[a] << ", fd "
        << fd;
  }
}

TEST(Esdf, TrilinearGradientMatchesFiniteDifferences) {
  for (unsigned seed : {31u, 32u, 33u}) {
    const BinaryOccupancy o =
        gpa::test::randomOccupancy(makeBox({14, 11, 7}, {-6, 3, -2}, 0.1), 0.1, seed);
    Esdf esdf;
    esdf.compute(o);
    std::mt19937 rng(seed);
    int nonzero = 0;
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d p = smoothInteriorPoint(o.box, rng);
      ASSERT_TRUE(esdf.evaluate(p, 0.0).in_domain);
      nonzero += esdf.evaluate(p, 0.0).gradient.norm() > 0.1;
      expectGradientMatchesFd(esdf, p);
    }
    EXPECT_GT(nonzero, 100);
  }
}

TEST(Esdf, GradientIsZeroAlongAClampedAxis) {
  const BinaryOccupancy o = gpa::test::randomOccupancy(makeBox({8, 8, 8}), 0.1, 41u);
  Esdf esdf;
  esdf.compute(o);
  // within half a voxel of the x = 0 face, and in a box one voxel thick along z
  EXPECT_EQ(esdf.evaluate({0.02, 0.33, 0.41}, 0.0).gradient.x(), 0.0);
  EXPECT_EQ(esdf.evaluate({0.02, 0.33, 0.41}, 0.0).distance,
            esdf.evaluate({0.05, 0.33, 0.41}, 0.0).distance);
  const BinaryOccupancy flat = gpa::test::randomOccupancy(makeBox({8, 8, 1}), 0.2, 42u);
  esdf.compute(flat);
  EXPECT_EQ(esdf.evaluate({0.33, 0.41, 0.07}, 0.0).gradient.z(), 0.0);
}

// A random point outside the box at distance e in [0.01 r, 10 r] from it (faces, edges, corners).
// Not closer: within ~0.005 r of a face the trilinear d(c) may exceed the true distance at c by
// up to ~0.006 r (interpolating a cone near its apex), so max(e, d(c) - e) is a lower bound on
// the distance to obstacle centres only up to that much there.
Eigen::Vector3d outsidePoint(const VoxelBox& box, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d lo = box.minCorner(), hi = box.maxCorner();
  for (;;) {
    Eigen::Vector3d p;
    for (int a = 0; a < 3; ++a)
      p[a] = lo[a] - 12 * box.resolution + unit(rng) * (hi[a] - lo[a] + 24 * box.resolution);
    const double e = (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
    if (e >= 0.01 * box.resolution && e <= 10 * box.resolution) return p;
  }
}

TEST(Esdf, OutsideIsALowerBoundOnTheDistanceToEveryObstacleCentre) {
  for (unsigned seed : {51u, 52u}) {
    const BinaryOccupancy o =
        gpa::test::randomOccupancy(makeBox({10, 9, 6}, {2, -7, -3}, 0.1), 0.05, seed);
    Esdf esdf;
    esdf.compute(o);
    std::vector<Eigen::Vector3d> centres;
    for (int z = 0; z < 6; ++z)
      for (int y = 0; y < 9; ++y)
        for (int x = 0; x < 10; ++x)
          if (o.occupied[o.box.linear({x, y, z})])
            centres.push_back(gpa::map::voxelCenter(globalIndex(o.box, x, y, z), 0.1));
    ASSERT_FALSE(centres.empty());
    std::mt19937 rng(seed);
    for (int k = 0; k < 2000; ++k) {
      const Eigen::Vector3d p = outsidePoint(o.box, rng);
      double truth = std::numeric_limits<double>::infinity();
      for (const auto& c : centres) truth = std::min(truth, (p - c).norm());
      const auto s = esdf.evaluate(p, 0.0);
      EXPECT_FALSE(s.in_domain);
      EXPECT_LE(s.distance, truth + 1e-12) << p.transpose();
      // the documented value, max(e, d(c) - e) with c the nearest point of the box
      const Eigen::Vector3d c = p.cwiseMax(o.box.minCorner()).cwiseMin(o.box.maxCorner());
      const double e = (p - c).norm();
      EXPECT_NEAR(s.distance, std::max(e, esdf.evaluate(c, 0.0).distance - e), 1e-12);
    }
  }
}

TEST(Esdf, OutsideIsContinuousAtTheFaces) {
  const BinaryOccupancy o =
      gpa::test::randomOccupancy(makeBox({10, 9, 6}, {-4, 0, 1}, 0.1), 0.08, 61u);
  Esdf esdf;
  esdf.compute(o);
  std::mt19937 rng(61u);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector3d lo = o.box.minCorner(), hi = o.box.maxCorner();
  int checked = 0;
  for (int k = 0; k < 600; ++k) {
    const int axis = k % 3;
    const bool high = (k / 3) % 2 == 1;
    Eigen::Vector3d c =
        lo + (hi - lo).cwiseProduct(Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
    c[axis] = high ? hi[axis] : lo[axis];
    const auto at_face = esdf.evaluate(c, 0.0);
    ASSERT_TRUE(at_face.in_domain);
    if (at_face.distance < 0.0) continue;  // there max(e, d - e) tends to 0, not to d
    Eigen::Vector3d p = c;
    p[axis] += high ? 1e-9 : -1e-9;
    const auto just_out = esdf.evaluate(p, 0.0);
    EXPECT_FALSE(just_out.in_domain);
    EXPECT_NEAR(just_out.distance, at_face.distance, 2e-9);
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

TEST(Esdf, OutsideGradientMatchesFiniteDifferences) {
  const BinaryOccupancy o =
      gpa::test::randomOccupancy(makeBox({10, 9, 6}, {-4, 0, 1}, 0.1), 0.08, 71u);
  Esdf esdf;
  esdf.compute(o);
  std::mt19937 rng(71u);
  int tested = 0;
  for (int k = 0; k < 3000 && tested < 300; ++k) {
    const Eigen::Vector3d p = outsidePoint(o.box, rng);
    const Eigen::Vector3d lo = o.box.minCorner(), hi = o.box.maxCorner();
    const Eigen::Vector3d c = p.cwiseMax(lo).cwiseMin(hi);
    // keep the stencil (+-2e-5 m) on one branch of max(e, d - e), in one projection region and,
    // for the free coordinates of c, inside one cell of the interpolant
    const double e = (p - c).norm();
    const double dc = esdf.evaluate(c, 0.0).distance;
    if (std::abs(e - (dc - e)) < 1e-3) continue;
    bool smooth = true;
    for (int a = 0; a < 3; ++a) {
      smooth = smooth && std::abs(p[a] - lo[a]) > 1e-3 && std::abs(p[a] - hi[a]) > 1e-3;
      if (c[a] == p[a]) {
        const double u = (c[a] - lo[a]) / o.box.resolution - 0.5;
        smooth = smooth && std::abs(u - std::round(u)) > 0.01;
      }
    }
    if (!smooth) continue;
    expectGradientMatchesFd(esdf, p);
    ++tested;
  }
  EXPECT_EQ(tested, 300);
}

TEST(Esdf, RecomputeWithOtherSizesStaysExact) {
  Esdf esdf;
  const BinaryOccupancy a = gpa::test::randomOccupancy(makeBox({15, 12, 8}), 0.1, 81u);
  const BinaryOccupancy b = gpa::test::randomOccupancy(makeBox({6, 20, 3}, {-10, 4, 7}), 0.2, 82u);
  const BinaryOccupancy c = gpa::test::randomOccupancy(makeBox({25, 14, 9}, {1, 1, 1}), 0.05, 83u);
  esdf.compute(a);
  expectExact(esdf, a, "first box");
  esdf.compute(b);
  EXPECT_EQ(esdf.box().size, b.box.size);
  expectExact(esdf, b, "smaller box");
  esdf.compute(c);
  expectExact(esdf, c, "larger box");
  esdf.compute(a);
  expectExact(esdf, a, "first box again");
}

TEST(Esdf, NegativeMinIndexMapsWorldPositions) {
  const double r = 0.25;
  const VoxelBox box = makeBox({9, 6, 5}, {-7, 3, -4}, r);
  BinaryOccupancy o = gpa::test::emptyOccupancy(box);
  const Eigen::Vector3i site(-4, 5, -2);  // global index, centre (-0.875, 1.375, -0.375)
  o.occupied[box.linear(site - box.min_index)] = 1;
  Esdf esdf;
  esdf.compute(o);
  const Eigen::Vector3d w(-0.875, 1.375, -0.375);
  EXPECT_TRUE(gpa::map::voxelCenter(site, r).isApprox(w));
  EXPECT_NEAR(esdf.evaluate(w, 0.0).distance, 0.0, 1e-6);
  // along an axis the interpolant is exactly the distance between centres
  EXPECT_NEAR(esdf.evaluate(w + Eigen::Vector3d(0.1, 0, 0), 0.0).distance, 0.1, 1e-6);
  EXPECT_NEAR(esdf.evaluate(w + Eigen::Vector3d(0, -0.4, 0), 0.0).distance, 0.4, 1e-6);
  EXPECT_NEAR(esdf.evaluate(w + Eigen::Vector3d(0, 0, 0.3), 0.0).distance, 0.3, 1e-6);
  EXPECT_NEAR(esdf.evaluate(w + Eigen::Vector3d(0, 0, 0.3), 0.0).gradient.z(), 1.0, 1e-6);
  // within half a voxel of the top face the value is that of the top centres (0.5 from the site)
  EXPECT_NEAR(esdf.evaluate(w + Eigen::Vector3d(0, 0, 0.55), 0.0).distance, 0.5, 1e-6);
  // at voxel centres: the Euclidean distance between centres
  for (const Eigen::Vector3i& g :
       {Eigen::Vector3i(-7, 3, -4), Eigen::Vector3i(1, 8, 0), Eigen::Vector3i(-2, 4, -3)}) {
    ASSERT_TRUE(box.contains(g));
    const double truth = (gpa::map::voxelCenter(g, r) - w).norm();
    EXPECT_NEAR(esdf.voxelDistance(g), truth, 1e-6);
    EXPECT_NEAR(esdf.evaluate(gpa::map::voxelCenter(g, r), 0.0).distance, truth, 1e-6);
  }
  // the box spans x in [-1.75, 0.5), y in [0.75, 2.25), z in [-1, 0.25): these are outside
  EXPECT_FALSE(esdf.evaluate({0.6, 1.375, -0.375}, 0.0).in_domain);
  EXPECT_FALSE(esdf.evaluate({-0.875, 0.7, -0.375}, 0.0).in_domain);
  EXPECT_TRUE(esdf.evaluate({-1.7, 0.8, 0.2}, 0.0).in_domain);
}

TEST(Esdf, SurfaceSceneMatchesBoundaryBruteForce) {
  // a small version of the benchmark scene (the window itself is checked in gpa-bench)
  const VoxelBox box = makeBox({30, 30, 12}, {-15, -15, 0});
  const BinaryOccupancy o = gpa::test::surfaceScene(box, 3u, 3);
  Esdf esdf;
  esdf.compute(o);
  expectExact(esdf, o, "surface scene");
}

}  // namespace

// nearestVoxelWithClearance against a search over every voxel of the box, with the brute-force
// field as its truth: the distance from p to the answer is the least any qualifying voxel has.
TEST(Esdf, NearestVoxelWithClearanceIsTheBruteForceNearest) {
  const VoxelBox box = makeBox({16, 14, 12}, {-8, -3, 2});
  const BinaryOccupancy o = gpa::test::randomOccupancy(box, 0.04, 11);
  Esdf esdf;
  esdf.compute(o);
  const std::vector<double> truth = gpa::test::bruteForceSignedDistance(o);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int found = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d p =
        box.minCorner() +
        (box.maxCorner() - box.minCorner()).cwiseProduct(Eigen::Vector3d(u(rng), u(rng), u(rng)));
    const double clearance = 0.1 + 0.2 * u(rng), radius = 0.3 * u(rng) + 0.05;
    double want = std::numeric_limits<double>::infinity();
    for (int z = 0; z < box.size.z(); ++z)
      for (int y = 0; y < box.size.y(); ++y)
        for (int x = 0; x < box.size.x(); ++x) {
          if (truth[box.linear({x, y, z})] < clearance - 1e-6) continue;
          const double d =
              (gpa::map::voxelCenter(globalIndex(box, x, y, z), box.resolution) - p).norm();
          if (d <= radius) want = std::min(want, d);
        }
    const std::optional<Eigen::Vector3d> got =
        gpa::map::nearestVoxelWithClearance(esdf, p, clearance, radius);
    SCOPED_TRACE(testing::Message()
                 << "p " << p.transpose() << " clearance " << clearance << " radius " << radius);
    ASSERT_EQ(got.has_value(), std::isfinite(want));
    if (!got) continue;
    ++found;
    EXPECT_NEAR((*got - p).norm(), want, 1e-9);
    EXPECT_GE(esdf.evaluate(*got, 0.0).distance, clearance - 1e-5);
  }
  EXPECT_GT(found, 50);  // both outcomes are exercised
  EXPECT_LT(found, 200);
  EXPECT_FALSE(gpa::map::nearestVoxelWithClearance(Esdf{}, {0, 0, 0}, 0.1, 1.0).has_value());
}
