// The global map against the geometry it was fed and against OctoMap's own reader: a synthetic
// depth scan of a wall and a box (occupied at the surfaces, free along the rays, unknown in the
// shadow), voxel-grid downsampling of a plane of known area, the .bt export read back by
// octomap::OcTree, the round trip, malformed streams, display decimation and prior points.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/map/depth_points.hpp"
#include "planner/map/global/global_map.hpp"

using Eigen::Vector3d;
using Eigen::Vector3f;
using gpa::map::DisplayVoxel;
using gpa::map::GlobalMap;
using gpa::map::GlobalMapConfig;

namespace {

// The scene, in voxel centres of the 0.1 m grid so that no surface lies on a voxel boundary: a
// wall x = 3.05 over |y| <= 2, |z| <= 1.5, and in front of it the face x = 1.55 of a box over
// |y|, |z| <= 0.3. The camera sits at the origin looking along +x (identity pose).
constexpr double kWallX = 3.05, kWallHalfY = 2.0, kWallHalfZ = 1.5;
constexpr double kBoxX = 1.55, kBoxHalf = 0.3;

// Depth along the optical axis (= world x here) of each pixel, by exact ray-plane intersection.
gpa::geometry::DepthImage sceneDepth(const gpa::geometry::CameraModel& camera) {
  const auto& k = camera.intrinsics;
  gpa::geometry::DepthImage depth(k.width, k.height);
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      const Vector3d d =
          camera.body_from_camera.linear() * camera.backProject(u, v, 1.0);  // d.x() == 1
      if (std::abs(kBoxX * d.y()) <= kBoxHalf && std::abs(kBoxX * d.z()) <= kBoxHalf)
        depth.at(u, v) = static_cast<float>(kBoxX);
      else if (std::abs(kWallX * d.y()) <= kWallHalfY && std::abs(kWallX * d.z()) <= kWallHalfZ)
        depth.at(u, v) = static_cast<float>(kWallX);
    }
  }
  return depth;
}

std::vector<Vector3f> scenePoints() {
  const gpa::geometry::CameraModel camera;
  return gpa::map::depthToWorldPoints(sceneDepth(camera), camera, gpa::geometry::Pose{});
}

GlobalMap mappedScene() {
  GlobalMap map;
  map.insertScan(scenePoints(), Vector3d::Zero());
  return map;
}

// OctoMap's own reader, as an independent look at what we wrote.
octomap::OcTree readWithOctomap(const GlobalMap& map) {
  std::stringstream stream;
  map.writeBinary(stream);
  octomap::OcTree tree(0.1);
  EXPECT_TRUE(tree.readBinary(stream));
  return tree;
}

using Key = std::tuple<int, int, int>;
Key keyOf(const Vector3f& p, double res) {
  return {static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res)),
          static_cast<int>(std::floor(p.z() / res))};
}

// Occupied full-resolution voxels of an OctoMap tree (a pruned leaf at depth d counts 8^(16-d)).
std::size_t octomapOccupiedVoxels(const octomap::OcTree& tree) {
  std::size_t n = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
    if (tree.isNodeOccupied(*it)) n += std::size_t{1} << (3 * (16 - it.getDepth()));
  return n;
}

// The two maps hold the same occupied voxels: same count, and every voxel of one is occupied in
// the other (both ways), with no duplicate in ours.
void expectSameOccupied(const GlobalMap& ours, const octomap::OcTree& theirs) {
  const std::vector<Vector3f> centers = ours.occupiedVoxelCenters();
  ASSERT_GT(centers.size(), 0u);
  EXPECT_EQ(centers.size(), ours.occupiedCount());
  EXPECT_EQ(centers.size(), octomapOccupiedVoxels(theirs));
  std::set<Key> keys;
  for (const Vector3f& c : centers) {
    keys.insert(keyOf(c, ours.resolution()));
    const octomap::OcTreeNode* node = theirs.search(c.x(), c.y(), c.z());
    ASSERT_NE(node, nullptr) << c.transpose();
    EXPECT_TRUE(theirs.isNodeOccupied(node)) << c.transpose();
  }
  EXPECT_EQ(keys.size(), centers.size());
  for (auto it = theirs.begin_leafs(); it != theirs.end_leafs(); ++it) {
    if (!theirs.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    EXPECT_TRUE(ours.isOccupied(Vector3d(c.x(), c.y(), c.z()))) << c;
  }
}

}  // namespace

TEST(GlobalMap, ScanOccupiesSurfacesFreesRaysLeavesShadowUnknown) {
  const GlobalMap map = mappedScene();
  const octomap::OcTree tree = readWithOctomap(map);
  const auto knownFree = [&](const Vector3d& p) {
    const octomap::OcTreeNode* node = tree.search(p.x(), p.y(), p.z());
    return node != nullptr && !tree.isNodeOccupied(node);
  };
  const auto unknown = [&](const Vector3d& p) {
    return tree.search(p.x(), p.y(), p.z()) == nullptr;
  };

  // The wall, away from its edges and from the box's shadow (|y|, |z| < 0.3 * 3.05 / 1.55 = 0.59:
  // the voxels centred at +-0.65 are clear of it).
  int wall = 0;
  for (int i = 0; i < 38; ++i) {
    for (int j = 0; j < 28; ++j) {
      const double y = -1.85 + 0.1 * i, z = -1.35 + 0.1 * j;
      if (std::abs(y) < 0.7 && std::abs(z) < 0.7) continue;
      EXPECT_TRUE(map.isOccupied(Vector3d(kWallX, y, z))) << "wall " << y << " " << z;
      ++wall;
    }
  }
  EXPECT_EQ(wall, 38 * 28 - 14 * 14);
  // The box face.
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
      EXPECT_TRUE(map.isOccupied(Vector3d(kBoxX, -0.25 + 0.1 * i, -0.25 + 0.1 * j)))
          << i << " " << j;

  // Along rays to the wall and to the box: known free, not occupied (up to 0.15 m before the
  // surface, i.e. short of the surface's own voxel).
  for (const Vector3d& end :
       {Vector3d(kWallX, 1.2, 0.9), Vector3d(kWallX, -1.6, -0.2), Vector3d(kWallX, 0.0, 1.1),
        Vector3d(kBoxX, 0.1, -0.1), Vector3d(kBoxX, -0.2, 0.2)}) {
    const double length = end.norm();
    for (double s = 0.2; s < length - 0.15; s += 0.05) {
      const Vector3d p = end * (s / length);
      EXPECT_FALSE(map.isOccupied(p)) << p.transpose();
      EXPECT_TRUE(knownFree(p)) << p.transpose();
    }
  }
  // Behind the wall, in the box's shadow, and outside the field of view: never observed.
  EXPECT_TRUE(unknown(Vector3d(3.6, 1.0, 0.5)));
  EXPECT_TRUE(unknown(Vector3d(2.5, 0.0, 0.0)));
  EXPECT_TRUE(unknown(Vector3d(2.0, 0.1, -0.1)));
  EXPECT_TRUE(unknown(Vector3d(-1.0, 0.0, 0.0)));
  EXPECT_TRUE(unknown(Vector3d(1.0, 0.0, 2.0)));
  EXPECT_FALSE(map.isOccupied(Vector3d(2.5, 0.0, 0.0)));
  EXPECT_FALSE(map.isOccupied(Vector3d(3.6, 1.0, 0.5)));
}

TEST(GlobalMap, MaxRangeTruncatesRays) {
  GlobalMapConfig config;
  config.max_range = 2.0;
  GlobalMap map(config);
  map.insertScan({Vector3f(3.05f, 0.05f, 0.05f)}, Vector3d::Zero());
  EXPECT_EQ(map.occupiedCount(), 0u);  // the end point lies beyond the range
  const octomap::OcTree tree = readWithOctomap(map);
  const octomap::OcTreeNode* near = tree.search(1.5, 0.05 * 1.5 / 3.05, 0.05 * 1.5 / 3.05);
  ASSERT_NE(near, nullptr);
  EXPECT_FALSE(tree.isNodeOccupied(near));
  EXPECT_EQ(tree.search(2.6, 0.05 * 2.6 / 3.05, 0.05 * 2.6 / 3.05), nullptr);
}

TEST(GlobalMap, VoxelGridDownsamplesAPlaneToOnePointPerLeaf) {
  // 1 m x 1 m of the plane x = 3.05 at 1 cm spacing; 0.1 m leaves aligned with the plane's square:
  // 10 x 10 leaves, so exactly 100 points are inserted.
  std::vector<Vector3f> dense;
  for (int i = 0; i < 100; ++i)
    for (int j = 0; j < 100; ++j)
      dense.emplace_back(3.05f, 0.005f + 0.01f * i, -0.5f + 0.005f + 0.01f * j);
  GlobalMap map;
  const GlobalMap::InsertStats stats = map.insertScan(dense, Vector3d::Zero());
  EXPECT_EQ(stats.input_points, 10000u);
  EXPECT_EQ(stats.inserted_points, 100u);
  EXPECT_EQ(map.occupiedCount(), 100u);
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      EXPECT_TRUE(map.isOccupied(Vector3d(3.05, 0.05 + 0.1 * i, -0.45 + 0.1 * j)));

  // A coarser leaf: 0.25 m leaves over the same square -> 4 x 4 (+ the partial leaves the square
  // reaches into when not aligned) = 16 to 25 points.
  GlobalMapConfig coarse;
  coarse.downsample_leaf = 0.25;
  GlobalMap coarse_map(coarse);
  const auto coarse_stats = coarse_map.insertScan(dense, Vector3d::Zero());
  EXPECT_GE(coarse_stats.inserted_points, 16u);
  EXPECT_LE(coarse_stats.inserted_points, 25u);

  // The camera scan: 320 x 240 pixels, of which the wall and the box fill about 63 % (the wall's
  // 4 x 3 m of the 5 x 3.8 m the view spans at 3.05 m).
  const std::vector<Vector3f> scan = scenePoints();
  GlobalMap scan_map;
  const auto scan_stats = scan_map.insertScan(scan, Vector3d::Zero());
  EXPECT_EQ(scan_stats.input_points, scan.size());
  EXPECT_GT(scan_stats.input_points, 40000u);
  EXPECT_LT(scan_stats.input_points, 55000u);
  // Wall 4 x 3 m = 1200 leaves minus the shadow (~1.2 x 1.2 m = 144), plus the face 6 x 6 = 36.
  EXPECT_GT(scan_stats.inserted_points, 1000u);
  EXPECT_LT(scan_stats.inserted_points, 1400u);
}

TEST(GlobalMap, BinaryExportMatchesOctomapsOwnReader) {
  const GlobalMap map = mappedScene();
  std::stringstream stream;
  map.writeBinary(stream);
  const std::string bytes = stream.str();
  EXPECT_EQ(bytes.rfind("# Octomap OcTree binary file", 0), 0u);
  octomap::OcTree tree(0.1);
  std::istringstream in(bytes);
  ASSERT_TRUE(tree.readBinary(in));
  EXPECT_DOUBLE_EQ(tree.getResolution(), 0.1);
  expectSameOccupied(map, tree);
}

TEST(GlobalMap, ReadBinaryRoundTrip) {
  const GlobalMap map = mappedScene();
  std::stringstream stream;
  map.writeBinary(stream);
  const GlobalMap back = GlobalMap::readBinary(stream);
  EXPECT_DOUBLE_EQ(back.resolution(), 0.1);
  EXPECT_EQ(back.occupiedCount(), map.occupiedCount());
  expectSameOccupied(back, readWithOctomap(map));

  // Another resolution: the read map takes the file's.
  GlobalMapConfig config;
  config.resolution = 0.25;
  GlobalMap coarse(config);
  coarse.insertOccupied({Vector3f(1.1f, 2.2f, -0.3f), Vector3f(-4.0f, 0.6f, 1.9f)});
  std::stringstream coarse_stream;
  coarse.writeBinary(coarse_stream);
  const GlobalMap coarse_back = GlobalMap::readBinary(coarse_stream);
  EXPECT_DOUBLE_EQ(coarse_back.resolution(), 0.25);
  EXPECT_EQ(coarse_back.occupiedCount(), 2u);
  EXPECT_TRUE(coarse_back.isOccupied(Vector3d(1.1, 2.2, -0.3)));
  EXPECT_TRUE(coarse_back.isOccupied(Vector3d(-4.0, 0.6, 1.9)));
  EXPECT_FALSE(coarse_back.isOccupied(Vector3d(1.1, 2.6, -0.3)));

  // An empty map round-trips to an empty map.
  std::stringstream empty_stream;
  GlobalMap().writeBinary(empty_stream);
  EXPECT_EQ(GlobalMap::readBinary(empty_stream).occupiedCount(), 0u);
}

TEST(GlobalMap, MalformedBinaryStreamsThrow) {
  std::stringstream good_stream;
  mappedScene().writeBinary(good_stream);
  const std::string good = good_stream.str();
  const std::size_t data = good.find("data\n") + 5;
  ASSERT_NE(good.find("data\n"), std::string::npos);
  ASSERT_GT(good.size(), data + 100);

  const auto expectThrow = [](const std::string& bytes, const std::string& reason) {
    std::istringstream in(bytes);
    try {
      GlobalMap::readBinary(in);
      ADD_FAILURE() << "no error for: " << reason;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("OctoMap binary tree"), std::string::npos) << e.what();
    }
  };
  expectThrow("", "empty");
  expectThrow("hello, world\n", "not a .bt");
  expectThrow("# Octomap OcTree file\nid OcTree\nsize 1\nres 0.1\ndata\n\0\0",
              "the text format's header");
  expectThrow(good.substr(0, data + (good.size() - data) / 2), "truncated data");
  expectThrow(good.substr(0, data - 3), "truncated header");
  const std::size_t size_at = good.find("size ") + 5, size_end = good.find('\n', size_at);
  const unsigned long nodes = std::stoul(good.substr(size_at, size_end - size_at));
  ASSERT_GT(nodes, 100u);
  std::string wrong_size = good;
  wrong_size.replace(size_at, size_end - size_at, std::to_string(nodes + 1));  // one node too many
  expectThrow(wrong_size, "size mismatch");
  std::string bad_res = good;
  bad_res[bad_res.find("res ") + 4] = '-';
  expectThrow(bad_res, "negative resolution");
  // Every node claiming eight inner children: deeper than the tree's 16 levels. OctoMap's own
  // reader would recurse once per two bytes (half a million frames here) and overflow the stack.
  std::string too_deep = "# Octomap OcTree binary file\nid OcTree\nsize 100\nres 0.1\ndata\n";
  too_deep.append(std::size_t{1} << 20, '\xff');
  expectThrow(too_deep, "too deep");
}

TEST(GlobalMap, DisplayDecimationRespectsTheBudgetAndCoversEveryLeaf) {
  const GlobalMap map = mappedScene();
  const std::vector<Vector3f> leaves = map.occupiedVoxelCenters();
  ASSERT_GT(leaves.size(), 1000u);
  const double res = map.resolution();

  const auto covered = [](const std::vector<DisplayVoxel>& voxels, const Vector3f& p) {
    for (const DisplayVoxel& v : voxels)
      if (((p - v.center).array().abs() <= 0.5f * v.size + 1e-4f).all()) return true;
    return false;
  };
  for (std::size_t budget :
       {std::size_t{1000000}, leaves.size(), std::size_t{500}, std::size_t{60}, std::size_t{8}}) {
    const std::vector<DisplayVoxel> voxels = map.occupiedForDisplay(budget);
    ASSERT_FALSE(voxels.empty()) << budget;
    EXPECT_LE(voxels.size(), budget);
    for (const DisplayVoxel& v : voxels) {
      const double ratio = v.size / res;
      EXPECT_NEAR(ratio / std::exp2(std::round(std::log2(ratio))), 1.0, 1e-5)
          << v.size;  // a power of two
      // Every display voxel holds an occupied leaf (nothing shown where nothing is).
      bool holds = false;
      for (const Vector3f& p : leaves)
        if (((p - v.center).array().abs() <= 0.5f * v.size).all()) holds = true;
      EXPECT_TRUE(holds) << v.center.transpose() << " " << v.size;
    }
    for (const Vector3f& p : leaves)
      ASSERT_TRUE(covered(voxels, p)) << budget << ": " << p.transpose();
    if (budget >= leaves.size()) {
      // The full resolution fits: exactly the leaves.
      EXPECT_EQ(voxels.size(), leaves.size());
      for (const DisplayVoxel& v : voxels) EXPECT_NEAR(v.size, res, 1e-6);
    }
  }
  // The finest depth that fits: one voxel less than the full count forces a coarser level, which
  // has strictly fewer voxels.
  const auto coarser = map.occupiedForDisplay(leaves.size() - 1);
  EXPECT_LT(coarser.size(), leaves.size());
  EXPECT_GT(coarser.size(), leaves.size() / 8);
  EXPECT_TRUE(map.occupiedForDisplay(0).empty());
  EXPECT_TRUE(GlobalMap().occupiedForDisplay(100).empty());
}

TEST(GlobalMap, InsertOccupiedMarksThePoints) {
  GlobalMap map;
  const std::vector<Vector3f> points = {
      Vector3f(0.05f, 0.05f, 0.05f), Vector3f(0.07f, 0.02f, 0.08f),  // same voxel
      Vector3f(1.23f, -4.56f, 0.78f), Vector3f(-10.0f, 3.3f, 2.05f), Vector3f(NAN, 0.0f, 0.0f)};
  map.insertOccupied(points);
  EXPECT_EQ(map.occupiedCount(), 3u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_TRUE(map.isOccupied(points[i].cast<double>())) << i;
  EXPECT_FALSE(map.isOccupied(Vector3d(0.15, 0.05, 0.05)));
  EXPECT_FALSE(map.isOccupied(Vector3d(1.23, -4.56, 0.9)));
  // The occupied centres are the centres of those voxels.
  std::set<Key> expected = {keyOf(points[0], 0.1), keyOf(points[2], 0.1), keyOf(points[3], 0.1)},
                got;
  for (const Vector3f& c : map.occupiedVoxelCenters()) got.insert(keyOf(c, 0.1));
  EXPECT_EQ(got, expected);
  // No raycasting: nothing became known free.
  const octomap::OcTree tree = readWithOctomap(map);
  EXPECT_EQ(tree.search(0.6, -2.2, 0.4), nullptr);
  expectSameOccupied(map, tree);
}

TEST(GlobalMap, PrunedLeavesExpandToFullResolution) {
  // 8 leaves filling one depth-15 node: OctoMap prunes them into one node of twice the size.
  GlobalMap map;
  std::vector<Vector3f> cube;
  for (float x : {0.05f, 0.15f})
    for (float y : {0.05f, 0.15f})
      for (float z : {0.05f, 0.15f}) cube.emplace_back(x, y, z);
  map.insertOccupied(cube);
  std::stringstream stream;
  map.writeBinary(stream);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(stream));
  tree.prune();
  ASSERT_EQ(tree.getNumLeafNodes(), 1u);  // pruned into one 0.2 m leaf
  std::stringstream pruned;
  tree.writeBinary(pruned);
  const GlobalMap back = GlobalMap::readBinary(pruned);
  EXPECT_EQ(back.occupiedCount(), 8u);
  std::set<Key> expected, got;
  for (const Vector3f& p : cube) expected.insert(keyOf(p, 0.1));
  for (const Vector3f& c : back.occupiedVoxelCenters()) got.insert(keyOf(c, 0.1));
  EXPECT_EQ(got, expected);
}
