// The rolling local grid: ring-buffer indexing while the window moves, raycasting of synthetic
// depth of known geometry (surfaces occupied, free space cleared, shadows unknown), the log-odds
// votes, counting inflation against brute force, floor and ceiling, and bad input.
#include <gtest/gtest.h>

#include <random>
#include <set>

#include "common/depth_raycast.hpp"
#include "common/poses.hpp"
#include "planner/map/esdf.hpp"
#include "planner/map/occupancy_grid.hpp"

namespace gpa::map {
namespace {

using geometry::CameraModel;
using geometry::Pose;

CameraModel defaultCamera() { return CameraModel{}; }

using test::poseAt;

// A wall facing the camera at x = 3.03 m (off voxel faces, so that the voxel a face-on surface
// falls in is unambiguous) and a pillar in front of it.
traj::AnalyticDistanceField wallAndPillar() {
  traj::AnalyticDistanceField w;
  w.boxes.push_back({Eigen::Vector3d(3.03, -8, -3), Eigen::Vector3d(3.3, 8, 5)});
  w.cylinders.push_back({Eigen::Vector2d(1.5, 0.4), 0.25, -3.0, 5.0});
  return w;
}

TEST(RingBuffer, SlotsAreABijectionAndRoundTripWhileTheWindowMoves) {
  RingBuffer ring(Eigen::Vector3i(7, 5, 3), 0.1);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> jump(-40, 40);
  for (int trial = 0; trial < 50; ++trial) {
    ring.setWindowMin(Eigen::Vector3i(jump(rng), jump(rng), jump(rng)));
    std::set<std::size_t> seen;
    const VoxelBox& w = ring.window();
    for (int z = 0; z < w.size.z(); ++z)
      for (int y = 0; y < w.size.y(); ++y)
        for (int x = 0; x < w.size.x(); ++x) {
          const Eigen::Vector3i g = w.min_index + Eigen::Vector3i(x, y, z);
          const std::size_t s = ring.linearSlot(g);
          ASSERT_LT(s, w.count());
          EXPECT_TRUE(seen.insert(s).second) << "two voxels share slot " << s;
          EXPECT_EQ(ring.globalOf(s), g);
        }
    EXPECT_EQ(seen.size(), w.count());
  }
}

TEST(Camera, DefaultExtrinsicsFollowTheConventions) {
  const Eigen::Isometry3d t = geometry::defaultBodyFromCamera();
  EXPECT_TRUE(t.linear().col(2).isApprox(Eigen::Vector3d::UnitX()));   // camera z -> body x
  EXPECT_TRUE(t.linear().col(0).isApprox(-Eigen::Vector3d::UnitY()));  // camera x -> -body y
  EXPECT_TRUE(t.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ()));  // camera y -> -body z
  EXPECT_TRUE(t.translation().isZero());
  EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-12);
  const CameraModel cam;
  Eigen::Vector2d px;
  ASSERT_TRUE(cam.project(cam.backProject(100.0, 50.0, 3.7), px));
  EXPECT_NEAR(px.x(), 100.0, 1e-9);
  EXPECT_NEAR(px.y(), 50.0, 1e-9);
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0, 0, -1), px));
}

struct Fused {
  LocalOccupancyGrid grid;
  geometry::DepthImage depth;
};

Fused fuse(const traj::AnalyticDistanceField& world, const Pose& pose, LocalGridConfig config = {},
           const CameraModel& cam = defaultCamera()) {
  Fused f{LocalOccupancyGrid(config), test::renderDepth(world, cam, pose)};
  f.grid.moveTo(pose.position);
  f.grid.integrate(f.depth, cam, pose);
  return f;
}

// Every surface point the camera sees lies in an occupied voxel; points well in front of the
// surfaces along the same rays are free (never occupied); the pillar's shadow stays unknown.
void expectSurfacesAndFreeSpace(const traj::AnalyticDistanceField& world, const Pose& pose,
                                const Fused& f, const CameraModel& cam, double min_free_fraction) {
  const Eigen::Isometry3d wc = pose.worldFromBody() * cam.body_from_camera;
  const LocalGridConfig& c = f.grid.config();
  int surfaces = 0, surfaces_occupied = 0, free_samples = 0, free_ok = 0;
  for (int v = 0; v < cam.intrinsics.height; v += c.pixel_skip) {
    for (int u = 0; u < cam.intrinsics.width; u += c.pixel_skip) {
      const double z = f.depth.at(u, v);
      if (!(z > 0.0)) continue;
      const Eigen::Vector3d pc = cam.backProject(u, v, z);
      if (pc.norm() > c.max_range) continue;
      const Eigen::Vector3d hit = wc * pc;
      if (!f.grid.window().contains(voxelIndex(hit, c.resolution))) continue;
      ++surfaces;
      surfaces_occupied += f.grid.occupied(hit) ? 1 : 0;
      for (double s = 0.1; s < 0.95; s += 0.1) {
        const Eigen::Vector3d p = wc * (pc * s);
        if (world.evaluate(p, 0.0).distance < 2.0 * c.resolution ||
            (p - wc.translation()).norm() < 0.3)
          continue;
        ++free_samples;
        EXPECT_FALSE(f.grid.occupied(p)) << "free space marked occupied at " << p.transpose();
        free_ok += f.grid.state(voxelIndex(p, c.resolution)) == VoxelState::kFree ? 1 : 0;
      }
    }
  }
  ASSERT_GT(surfaces, 1000);
  EXPECT_GE(surfaces_occupied, 0.999 * surfaces);
  ASSERT_GT(free_samples, 10000);
  EXPECT_GE(free_ok, min_free_fraction * free_samples) << free_ok << " of " << free_samples;
}

TEST(LocalOccupancyGrid, RaycastingOccupiesSurfacesAndClearsFreeSpace) {
  const auto world = wallAndPillar();
  const Pose pose = poseAt({0, 0, 1});
  const Fused f = fuse(world, pose);
  expectSurfacesAndFreeSpace(world, pose, f, defaultCamera(), 0.85);
  // behind the wall and in the pillar's shadow: unknown
  EXPECT_EQ(f.grid.state(voxelIndex(Eigen::Vector3d(3.8, 0, 1), 0.1)), VoxelState::kUnknown);
  EXPECT_EQ(f.grid.state(voxelIndex(Eigen::Vector3d(2.5, 0.4 * 2.5 / 1.5, 1), 0.1)),
            VoxelState::kUnknown);
  // behind the camera: unknown
  EXPECT_EQ(f.grid.state(voxelIndex(Eigen::Vector3d(-1, 0, 1), 0.1)), VoxelState::kUnknown);
}

// A saved grid (its voxels in each state) rebuilt in a fresh grid at the same window: every
// voxel's state and inflation as before, after the window has moved between frames (the replan
// snapshots of gpa-server rely on it).
TEST(LocalOccupancyGrid, ItsVoxelsInEachStateRebuildTheSameGrid) {
  const auto world = wallAndPillar();
  const Pose a = poseAt({0, 0, 1}), b = poseAt({0.73, 0.21, 1.05});
  LocalGridConfig config;
  config.virtual_floor = 0.0;
  LocalOccupancyGrid grid(config);
  grid.moveTo(a.position);
  grid.integrate(test::renderDepth(world, defaultCamera(), a), defaultCamera(), a);
  grid.moveTo(b.position);
  grid.integrate(test::renderDepth(world, defaultCamera(), b), defaultCamera(), b);
  const auto occupied = grid.voxels(VoxelState::kOccupied), free = grid.voxels(VoxelState::kFree);
  ASSERT_GT(occupied.size(), 500u);
  ASSERT_GT(free.size(), 5000u);
  LocalOccupancyGrid copy(config);
  copy.moveTo(b.position);
  EXPECT_EQ(copy.markFree(free), free.size());
  std::vector<Eigen::Vector3f> centres;
  for (const Eigen::Vector3i& v : occupied)
    centres.push_back(voxelCenter(v, config.resolution).cast<float>());
  EXPECT_EQ(copy.markOccupied(centres), centres.size());
  ASSERT_EQ(copy.window().min_index, grid.window().min_index);
  const VoxelBox& w = grid.window();
  int differ_state = 0, differ_inflated = 0;
  for (int z = 0; z < w.size.z(); ++z)
    for (int y = 0; y < w.size.y(); ++y)
      for (int x = 0; x < w.size.x(); ++x) {
        const Eigen::Vector3i v = w.min_index + Eigen::Vector3i(x, y, z);
        differ_state += grid.state(v) != copy.state(v);
        differ_inflated += grid.inflated(v) != copy.inflated(v);
      }
  EXPECT_EQ(differ_state, 0);
  EXPECT_EQ(differ_inflated, 0);
}

TEST(LocalOccupancyGrid, NaiveMarchingClearsEverythingEarlyStopNearlyAllAtAFractionOfTheCost) {
  auto world = wallAndPillar();
  world.boxes.push_back({Eigen::Vector3d(-5, -8, -1), Eigen::Vector3d(8, 8, 0)});  // a floor
  const Pose pose = poseAt({0, 0, 1});
  LocalGridConfig product;
  product.surface_thickness = 0.0;  // counts free-space votes only
  LocalGridConfig naive = product;
  naive.early_stop_run = 0;
  naive.skip_shared_end_voxels = false;
  LocalGridConfig ego = product;  // EGO-Planner's rule: stop at the first visited voxel
  ego.early_stop_run = 1;
  const Fused n = fuse(world, pose, naive);
  expectSurfacesAndFreeSpace(world, pose, n, defaultCamera(), 0.995);
  const Fused d = fuse(world, pose, product);
  expectSurfacesAndFreeSpace(world, pose, d, defaultCamera(), 0.85);
  auto stats = [&](const LocalGridConfig& c) {
    LocalOccupancyGrid g(c);
    g.moveTo(pose.position);
    return g.integrate(n.depth, defaultCamera(), pose);
  };
  const IntegrationStats sn = stats(naive), sd = stats(product), se = stats(ego);
  EXPECT_LT(sd.voxels_traversed * 20, sn.voxels_traversed);
  EXPECT_GE(sd.voxels_updated, 0.85 * sn.voxels_updated);
  EXPECT_LT(se.voxels_updated, 0.6 * sn.voxels_updated);  // why we do not stop at the first one
}

TEST(LocalOccupancyGrid, RotatedAndOffsetCamerasSeeTheRightPlace) {
  traj::AnalyticDistanceField world;
  world.boxes.push_back(
      {Eigen::Vector3d(-8, 2.53, -3), Eigen::Vector3d(8, 2.8, 5)});  // wall at y = 2.53
  CameraModel cam;
  cam.body_from_camera.translation() = Eigen::Vector3d(0.1, 0.0, 0.3);
  const Pose pose = poseAt({0.3, -0.2, 1.0}, M_PI / 2);  // facing +y
  const Fused f = fuse(world, pose, {}, cam);
  expectSurfacesAndFreeSpace(world, pose, f, cam, 0.85);
  EXPECT_TRUE(f.grid.occupied(Eigen::Vector3d(0.3, 2.55, 1.3)));
  EXPECT_FALSE(f.grid.occupied(Eigen::Vector3d(0.3, 2.0, 1.3)));
}

TEST(LocalOccupancyGrid, OneVotePerVoxelPerFrameAndClamping) {
  const auto world = wallAndPillar();
  const Pose pose = poseAt({0, 0, 1});
  LocalGridConfig naive;  // every ray marches all the way: free voxels are crossed by many rays
  naive.early_stop_run = 0;
  naive.skip_shared_end_voxels = false;
  Fused f = fuse(world, pose, naive);
  const Eigen::Vector3i wall = voxelIndex(Eigen::Vector3d(3.05, 0.0, 1.0), 0.1);
  const Eigen::Vector3i air = voxelIndex(Eigen::Vector3d(1.0, -1.0, 1.0), 0.1);
  const double hit = std::log(0.65 / 0.35), miss = std::log(0.35 / 0.65);
  EXPECT_NEAR(f.grid.logOdds(wall), hit, 1e-6);  // many rays end there: still one vote
  EXPECT_NEAR(f.grid.logOdds(air), miss, 1e-6);
  f.grid.integrate(f.depth, defaultCamera(), pose);
  EXPECT_NEAR(f.grid.logOdds(wall), 2 * hit, 1e-5);
  for (int i = 0; i < 10; ++i) f.grid.integrate(f.depth, defaultCamera(), pose);
  EXPECT_NEAR(f.grid.logOdds(wall), std::log(0.90 / 0.10), 1e-5);
  EXPECT_NEAR(f.grid.logOdds(air), std::log(0.12 / 0.88), 1e-5);
}

TEST(LocalOccupancyGrid, ReturnsBeyondMaxRangeClearOnlyUpToIt) {
  traj::AnalyticDistanceField world;
  world.boxes.push_back({Eigen::Vector3d(6.0, -20, -10), Eigen::Vector3d(6.5, 20, 10)});
  const Pose pose = poseAt({0, 0, 1});
  LocalGridConfig wide;
  wide.size = Eigen::Vector3d(10.0, 10.0, 4.0);  // centred on the camera, reaching past max_range
  const Fused f = fuse(world, pose, wide);
  EXPECT_TRUE(f.grid.occupiedVoxelCenters().empty());
  EXPECT_EQ(f.grid.state(voxelIndex(Eigen::Vector3d(4.35, 0, 1), 0.1)), VoxelState::kFree);
  EXPECT_EQ(f.grid.state(voxelIndex(Eigen::Vector3d(4.65, 0, 1), 0.1)), VoxelState::kUnknown);
}

TEST(LocalOccupancyGrid, NoReturnPixelsCarryNoInformation) {
  LocalOccupancyGrid grid;
  geometry::DepthImage empty(640, 480);
  empty.at(10, 10) = std::numeric_limits<float>::quiet_NaN();
  const IntegrationStats s = grid.integrate(empty, defaultCamera(), poseAt({0, 0, 1}));
  EXPECT_EQ(s.rays, 0u);
  EXPECT_EQ(s.voxels_updated, 0u);
}

// inflated(v) must equal "some occupied voxel lies within the radius", after fusion and moves.
void expectInflationMatchesBruteForce(const LocalOccupancyGrid& grid) {
  const VoxelBox& w = grid.window();
  std::vector<Eigen::Vector3i> occupied;
  for (const Eigen::Vector3f& c : grid.occupiedVoxelCenters())
    occupied.push_back(voxelIndex(c.cast<double>(), w.resolution));
  const double r = grid.config().inflation_radius / w.resolution;
  int mismatches = 0, inflated = 0;
  for (int z = 0; z < w.size.z(); ++z)
    for (int y = 0; y < w.size.y(); ++y)
      for (int x = 0; x < w.size.x(); ++x) {
        const Eigen::Vector3i g = w.min_index + Eigen::Vector3i(x, y, z);
        bool truth = false;
        for (const auto& o : occupied)
          truth = truth || (o - g).cast<double>().squaredNorm() <= r * r + 1e-9;
        inflated += truth;
        mismatches += truth != grid.inflated(g);
      }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(inflated, 100);
}

TEST(LocalOccupancyGrid, CountingInflationMatchesBruteForceWhileTheWindowMoves) {
  LocalGridConfig c;
  c.size = Eigen::Vector3d(4.0, 3.0, 2.0);
  c.inflation_radius = 0.25;
  LocalOccupancyGrid grid(c);
  const auto world = wallAndPillar();
  const CameraModel cam;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.6, 0.6);
  Eigen::Vector3d p(0.0, 0.0, 1.0);
  for (int step = 0; step < 6; ++step) {
    p += Eigen::Vector3d(0.35, jitter(rng), 0.3 * jitter(rng));
    const Pose pose = poseAt(p, 0.3 * jitter(rng));
    grid.moveTo(p);
    grid.integrate(test::renderDepth(world, cam, pose), cam, pose);
    expectInflationMatchesBruteForce(grid);
  }
}

TEST(LocalOccupancyGrid, MovingKeepsWhatStaysAndForgetsWhatLeaves) {
  LocalGridConfig c;
  c.size = Eigen::Vector3d(8.0, 6.0, 3.0);  // x in [-4, 4) around the start
  const Pose pose = poseAt({0, 0, 1});
  Fused f = fuse(wallAndPillar(), pose, c);
  const Eigen::Vector3i wall = voxelIndex(Eigen::Vector3d(3.05, 0.0, 1.0), 0.1);
  const Eigen::Vector3i near = voxelIndex(Eigen::Vector3d(0.55, 0.0, 1.05), 0.1);
  ASSERT_EQ(f.grid.state(near), VoxelState::kFree);
  const float wall_l = f.grid.logOdds(wall);
  ASSERT_TRUE(f.grid.occupied(wall));
  f.grid.moveTo(Eigen::Vector3d(2.0, 0.3, 1.2));  // x in [-2, 6): both stay
  EXPECT_EQ(f.grid.logOdds(wall), wall_l);
  EXPECT_EQ(f.grid.state(near), VoxelState::kFree);
  f.grid.moveTo(Eigen::Vector3d(5.0, 0.3, 1.2));  // x in [1, 9): x = 0.55 leaves
  EXPECT_EQ(f.grid.state(near), VoxelState::kUnknown);
  EXPECT_TRUE(f.grid.occupied(wall));
  f.grid.moveTo(Eigen::Vector3d(0.0, 0.0, 1.0));  // back: what left is unknown, not stale
  EXPECT_EQ(f.grid.state(near), VoxelState::kUnknown);
  f.grid.moveTo(Eigen::Vector3d(100.0, 0.0, 1.0));  // a jump: everything forgotten
  EXPECT_TRUE(f.grid.occupiedVoxelCenters().empty());
}

// A 6 x 6 x 4 m window with a virtual floor at 0.2 m and ceiling at 2.5 m.
LocalGridConfig floorAndCeilingConfig() {
  LocalGridConfig c;
  c.size = Eigen::Vector3d(6.0, 6.0, 4.0);
  c.virtual_floor = 0.2;
  c.virtual_ceiling = 2.5;
  return c;
}

TEST(LocalOccupancyGrid, ExtractOccupancyMatchesQueriesWithFloorAndCeiling) {
  const LocalGridConfig c = floorAndCeilingConfig();
  const Pose pose = poseAt({0.0, 0.0, 1.0});
  const Fused f = fuse(wallAndPillar(), pose, c);
  BinaryOccupancy occ;
  f.grid.extractOccupancy(occ);
  ASSERT_EQ(occ.occupied.size(), occ.box.count());
  int mismatches = 0;
  for (int z = 0; z < occ.box.size.z(); ++z)
    for (int y = 0; y < occ.box.size.y(); ++y)
      for (int x = 0; x < occ.box.size.x(); ++x) {
        const Eigen::Vector3i l(x, y, z);
        mismatches += (occ.occupied[occ.box.linear(l)] != 0) !=
                      f.grid.occupied(Eigen::Vector3i(occ.box.min_index + l));
      }
  EXPECT_EQ(mismatches, 0);
  EXPECT_TRUE(f.grid.occupied(Eigen::Vector3d(0.0, 0.0, 0.15)));
  EXPECT_FALSE(f.grid.occupied(Eigen::Vector3d(0.0, 0.0, 0.25)));
  EXPECT_TRUE(f.grid.occupied(Eigen::Vector3d(0.0, 0.0, 2.55)));
  EXPECT_TRUE(f.grid.inflated(Eigen::Vector3d(0.0, 0.0, 0.45)));
  EXPECT_FALSE(f.grid.inflated(Eigen::Vector3d(0.0, -1.5, 1.2)));
}

// Trimming the virtual floor and ceiling to two layers each (what the planner hands its ESDF):
// the kept layers are the window's own, the half-spaces sit at the outermost kept solid centres,
// and the ESDF is the whole window's between floor and ceiling, and below the floor no deeper
// than the whole window's solid (independent truth: the untrimmed field).
TEST(LocalOccupancyGrid, TrimmedFloorAndCeilingGiveTheSameEsdf) {
  const LocalGridConfig c = floorAndCeilingConfig();
  const Pose pose = poseAt({0.0, 0.0, 1.0});
  const Fused f = fuse(wallAndPillar(), pose, c);
  BinaryOccupancy whole, trimmed;
  f.grid.extractOccupancy(whole);
  f.grid.extractOccupancy(trimmed, 2);
  EXPECT_FALSE(whole.solid_below || whole.solid_above);
  // window layers -10..29; solid: centres below 0.2 (..1) and above 2.5 (25..)
  ASSERT_EQ(whole.box.min_index.z(), -10);
  ASSERT_EQ(whole.box.size.z(), 40);
  EXPECT_EQ(trimmed.box.min_index.z(), 0);
  EXPECT_EQ(trimmed.box.size.z(), 27);
  EXPECT_EQ(trimmed.box.min_index.head<2>(), whole.box.min_index.head<2>());
  EXPECT_EQ(trimmed.box.size.head<2>(), whole.box.size.head<2>());
  ASSERT_TRUE(trimmed.solid_below && trimmed.solid_above);
  EXPECT_NEAR(*trimmed.solid_below, 0.15, 1e-12);
  EXPECT_NEAR(*trimmed.solid_above, 2.55, 1e-12);
  int mismatches = 0;
  for (int z = 0; z < trimmed.box.size.z(); ++z)
    for (int y = 0; y < trimmed.box.size.y(); ++y)
      for (int x = 0; x < trimmed.box.size.x(); ++x) {
        const Eigen::Vector3i g = trimmed.box.min_index + Eigen::Vector3i(x, y, z);
        mismatches += trimmed.occupied[trimmed.box.linear(g - trimmed.box.min_index)] !=
                      whole.occupied[whole.box.linear(g - whole.box.min_index)];
      }
  EXPECT_EQ(mismatches, 0);

  map::Esdf a, b;
  a.compute(whole);
  b.compute(trimmed);
  std::mt19937 rng(5u);
  const Eigen::Vector3d lo = whole.box.minCorner(), hi = whole.box.maxCorner();
  std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y()), uz(0.15, 2.55),
      deep(lo.z() + 0.05, 0.15);  // (the whole field is flat in its last half voxel)
  int differ = 0, shallower = 0;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d p(ux(rng), uy(rng), uz(rng));
    const traj::DistanceSample da = a.evaluate(p, 0.0), db = b.evaluate(p, 0.0);
    if (std::abs(da.distance - db.distance) > 1e-5 || (da.gradient - db.gradient).norm() > 1e-4) {
      if (++differ <= 3)
        ADD_FAILURE() << p.transpose() << ": whole " << da.distance << ", trimmed " << db.distance;
    }
    const Eigen::Vector3d q(ux(rng), uy(rng), deep(rng));  // in the floor
    const traj::DistanceSample qa = a.evaluate(q, 0.0), qb = b.evaluate(q, 0.0);
    if (!(qb.distance <= 0.0 && qa.distance <= qb.distance + 1e-5)) {
      if (++shallower <= 3)
        ADD_FAILURE() << q.transpose() << ": whole " << qa.distance << ", trimmed " << qb.distance;
    }
  }
  EXPECT_EQ(differ, 0);
  EXPECT_EQ(shallower, 0);
  // Below the window (unknown to the whole field, which counts it free) the trimmed one knows the
  // floor.
  const traj::DistanceSample under = b.evaluate(Eigen::Vector3d(0.0, 0.0, -1.5), 0.0);
  EXPECT_NEAR(under.distance, -1.65, 1e-9);
  EXPECT_EQ(under.gradient, Eigen::Vector3d::UnitZ());
  EXPECT_GT(a.evaluate(Eigen::Vector3d(0.0, 0.0, -1.5), 0.0).distance, 0.0);
  const traj::DistanceSample over = b.evaluate(Eigen::Vector3d(0.3, 0.0, 3.4), 0.0);
  EXPECT_NEAR(over.distance, 2.55 - 3.4, 1e-9);
  EXPECT_EQ(over.gradient, -Eigen::Vector3d::UnitZ());
  // solid_layers 0 (and a window wholly free of floor and ceiling) keep the whole window
  LocalGridConfig open = c;
  open.virtual_floor = -5.0;
  open.virtual_ceiling.reset();
  const Fused g = fuse(wallAndPillar(), pose, open);
  BinaryOccupancy kept;
  g.grid.extractOccupancy(kept, 2);
  EXPECT_EQ(kept.box.min_index, g.grid.window().min_index);
  EXPECT_EQ(kept.box.size, g.grid.window().size);
  EXPECT_FALSE(kept.solid_below || kept.solid_above);
}

TEST(LocalOccupancyGrid, MarkOccupiedSeedsAPriorMap) {
  LocalOccupancyGrid grid;
  const std::size_t inside =
      grid.markOccupied({Eigen::Vector3f(1.05f, 0.0f, 0.5f), Eigen::Vector3f(40.0f, 0.0f, 0.0f)});
  EXPECT_EQ(inside, 1u);
  EXPECT_TRUE(grid.occupied(Eigen::Vector3d(1.05, 0.0, 0.5)));
  EXPECT_TRUE(grid.inflated(Eigen::Vector3d(1.3, 0.0, 0.5)));
  EXPECT_FALSE(grid.inflated(Eigen::Vector3d(1.5, 0.0, 0.5)));
}

TEST(LocalOccupancyGrid, BadInputIsRejectedWithAClearMessage) {
  LocalOccupancyGrid grid;
  const CameraModel cam;
  auto message = [&](const geometry::DepthImage& d, const Pose& p) {
    try {
      grid.integrate(d, cam, p);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message(geometry::DepthImage(320, 240), poseAt({0, 0, 1})),
            "depth image is 320 x 240, the camera is 640 x 480");
  EXPECT_EQ(message(geometry::DepthImage(640, 480), poseAt({0, std::nan(""), 1})),
            "pose.p: not a finite position");
  Pose tilted = poseAt({0, 0, 1});
  tilted.orientation.coeffs() *= 2.0;
  EXPECT_EQ(message(geometry::DepthImage(640, 480), tilted), "pose.q: not a unit quaternion");
  LocalGridConfig bad;
  bad.resolution = 0.0;
  EXPECT_THROW(LocalOccupancyGrid{bad}, std::invalid_argument);
  bad = {};
  bad.max_range = 0.05;
  EXPECT_EQ(validate(bad), "max_range: must exceed min_range");
}

}  // namespace
}  // namespace gpa::map
