// Algorithm 1 on depth images of known geometry, rendered by exact ray casting: gaze through the
// gap between two pillars (margin clusters on both sides, a waypoint in the gap), beside both (a
// margin cluster, the waypoint on that side), on a pillar (a hit cluster), through a ring (a hit
// cluster, the waypoint in the hole), an empty scene (a straight path), and the same answers with
// holes, noise and speckle in the depth. Every expectation comes from the scene's geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/intent_scenes.hpp"
#include "planner/intent/intent.hpp"
#include "planner/intent/topological_path.hpp"

namespace gpa::intent {
namespace {

using test::kDronePosition;
using test::kLeftPillar;
using test::kPillarRadius;
using test::kRightPillar;

struct IntentRun {
  Intent intent;
  geometry::Pose pose;
};

// The whole gaze intent for a fixation on world point `look_at`, with identical cameras.
IntentRun intentLookingAt(const traj::AnalyticDistanceField& world, const Eigen::Vector3d& look_at,
                          const geometry::DepthImage* depth_override = nullptr,
                          const IntentConfig& config = {}) {
  const geometry::CameraModel cam;
  IntentRun run;
  run.pose = test::poseAt(kDronePosition);
  const geometry::DepthImage depth =
      depth_override ? *depth_override : test::renderDepth(world, cam, run.pose);
  FilteredGaze gaze;
  gaze.state = GazeState::kFixating;
  gaze.pixel = test::pixelOf(look_at, cam, run.pose);
  IntentEstimator estimator(config);
  run.intent = estimator.fromGaze(gaze, cam, cam, run.pose, depth);
  return run;
}

int countRole(const TopologyClusters& t, ClusterRole role) {
  return static_cast<int>(std::count_if(t.clusters.begin(), t.clusters.end(),
                                        [&](const Cluster& c) { return c.role == role; }));
}

const Cluster* findRole(const TopologyClusters& t, ClusterRole role) {
  for (const Cluster& c : t.clusters) {
    if (c.role == role) return &c;
  }
  return nullptr;
}

// Distance in the horizontal plane from a point to a pillar's axis.
double axisDistance(const Eigen::Vector3d& p, const Eigen::Vector2d& axis) {
  return (p.head<2>() - axis).norm();
}

// The smallest horizontal distance of the polyline (sampled every 1 cm) to a pillar's axis.
double pathAxisDistance(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector2d& axis) {
  double best = 1e9;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const int n = std::max(1, static_cast<int>((path[i + 1] - path[i]).norm() / 0.01));
    for (int k = 0; k <= n; ++k)
      best = std::min(best, axisDistance(path[i] + (path[i + 1] - path[i]) * k / n, axis));
  }
  return best;
}

TEST(TopologicalPath, GazeThroughTheGapFindsBothMarginsAndAWaypointInTheGap) {
  const IntentRun r = intentLookingAt(test::twoPillars(), {3.0, 0.0, 1.0});
  const TopologyClusters& t = r.intent.topology;
  ASSERT_TRUE(r.intent.topology_ran);
  EXPECT_TRUE(t.found_margin2);
  ASSERT_EQ(countRole(t, ClusterRole::kMargin1), 1);
  ASSERT_EQ(countRole(t, ClusterRole::kMargin2), 1);
  EXPECT_EQ(countRole(t, ClusterRole::kHit), 0);
  // One margin on each pillar. Pixels sample the visible half-cylinder evenly across its width, so
  // their centroid lies pi r / 4 in front of the axis (the floor is ground, removed).
  const Cluster& m1 = *findRole(t, ClusterRole::kMargin1);
  const Cluster& m2 = *findRole(t, ClusterRole::kMargin2);
  const double front = M_PI * kPillarRadius / 4.0;
  const bool m1_left = m1.center.y() > 0.0;
  EXPECT_NE(m1_left, m2.center.y() > 0.0) << "the margins lie on both sides of the gaze";
  for (const Cluster* c : {&m1, &m2}) {
    const Eigen::Vector2d axis = c->center.y() > 0.0 ? kLeftPillar : kRightPillar;
    EXPECT_NEAR(c->center.y(), axis.y(), 0.06);
    EXPECT_NEAR(c->center.x(), axis.x() - front, 0.08);
    // the box: the pillar's image columns, and the gaze outside it
    EXPECT_FALSE(c->bbox(0) <= 319.5 && 319.5 <= c->bbox(2));
    EXPECT_GT(c->points, 100);
  }
  // The waypoint: on the gaze ray at the pillars' depth, i.e. in the gap.
  ASSERT_EQ(r.intent.path.waypoints.size(), 1u);
  const Eigen::Vector3d w = r.intent.path.waypoints[0];
  EXPECT_NEAR(w.x(), 3.0 - front, 0.1);
  EXPECT_NEAR(w.y(), 0.0, 0.02);
  EXPECT_NEAR(w.z(), 1.0, 0.02);
  // The path runs through the gap, clear of both pillars.
  EXPECT_GT(pathAxisDistance(r.intent.path.path, kLeftPillar), 0.55);
  EXPECT_GT(pathAxisDistance(r.intent.path.path, kRightPillar), 0.55);
  // The local target: on the gaze ray at the perception range (the ray meets nothing in range).
  EXPECT_FALSE(r.intent.target.moved);
  EXPECT_LT((r.intent.target.point - Eigen::Vector3d(4.5, 0.0, 1.0)).norm(), 1e-6);
}

TEST(TopologicalPath, GazeBesideBothPutsTheWaypointOnThatSide) {
  for (const double side : {+1.0, -1.0}) {
    SCOPED_TRACE(side > 0 ? "left of both" : "right of both");
    const IntentRun r = intentLookingAt(test::twoPillars(), {3.0, 1.5 * side, 1.0});
    const TopologyClusters& t = r.intent.topology;
    EXPECT_FALSE(t.found_margin2) << "no merge of the two pillars' boxes holds the gaze";
    ASSERT_EQ(countRole(t, ClusterRole::kMargin1), 1);
    EXPECT_EQ(countRole(t, ClusterRole::kHit), 0);
    // c_m1 is the pillar nearer the gaze in the image
    const Eigen::Vector2d near_axis = side > 0 ? kLeftPillar : kRightPillar;
    EXPECT_NEAR(findRole(t, ClusterRole::kMargin1)->center.y(), near_axis.y(), 0.06);
    ASSERT_EQ(r.intent.path.waypoints.size(), 1u);
    const Eigen::Vector3d w = r.intent.path.waypoints[0];
    EXPECT_GT(side * w.y(), side * near_axis.y() + kPillarRadius + 0.3)
        << "the waypoint is beside the near pillar";
    EXPECT_GT(side * w.y(), 0.0);
    EXPECT_GT(pathAxisDistance(r.intent.path.path, near_axis), kPillarRadius + 0.3);
  }
}

TEST(TopologicalPath, GazeOnAPillarMarksAHitClusterAndStopsShortOfIt) {
  const Eigen::Vector3d surface(kLeftPillar.x() - kPillarRadius, kLeftPillar.y(), 1.0);
  const IntentRun r = intentLookingAt(test::twoPillars(), surface);
  const TopologyClusters& t = r.intent.topology;
  ASSERT_FALSE(t.clusters.empty());
  // the first cluster is the one under the gaze, and its box holds the gaze
  EXPECT_EQ(t.clusters[0].role, ClusterRole::kHit);
  EXPECT_NEAR(axisDistance(t.clusters[0].center, kLeftPillar), M_PI * kPillarRadius / 4.0, 0.04);
  EXPECT_EQ(countRole(t, ClusterRole::kHit), 1);
  EXPECT_EQ(countRole(t, ClusterRole::kMargin1), 1);  // the other pillar
  // registration met the pillar; the target stands off it on the gaze ray
  EXPECT_TRUE(r.intent.registration.hit_surface);
  const double range = (surface - kDronePosition).norm();
  EXPECT_NEAR(r.intent.registration.range, range, 0.01);
  EXPECT_TRUE(r.intent.target.moved);
  EXPECT_NEAR(r.intent.target.range, range - LocalTargetConfig{}.standoff, 0.01);
  const Eigen::Vector3d dir = (surface - kDronePosition).normalized();
  EXPECT_LT((r.intent.target.point - (kDronePosition + r.intent.target.range * dir)).norm(), 1e-6);
  // no waypoint lies beyond the target, so the path never enters the pillar
  EXPECT_GT(pathAxisDistance(r.intent.path.path, kLeftPillar), kPillarRadius + 0.5);
}

TEST(TopologicalPath, GazeThroughARingPutsTheWaypointInTheHole) {
  for (const bool wall : {false, true}) {
    SCOPED_TRACE(wall ? "a wall behind the ring" : "open space behind the ring");
    const IntentRun r = intentLookingAt(test::ring(wall), test::kRingCenter);
    const TopologyClusters& t = r.intent.topology;
    // the ring's box holds the gaze: a hit cluster centred in the hole
    const auto ring_hit = std::find_if(t.clusters.begin(), t.clusters.end(), [](const Cluster& c) {
      return c.role == ClusterRole::kHit && std::abs(c.center.x() - test::kRingCenter.x()) < 0.2;
    });
    ASSERT_NE(ring_hit, t.clusters.end());
    EXPECT_LT((ring_hit->center - test::kRingCenter).norm(), 0.1);
    if (wall) {
      EXPECT_EQ(t.clusters[0].role, ClusterRole::kHit);  // the wall under the gaze comes first
      EXPECT_GT(t.clusters[0].center.x(), 3.9);
      EXPECT_TRUE(r.intent.target.moved);
      EXPECT_LT(r.intent.target.point.x(), 4.0 - 0.5);
      // the target now stands just past the ring, closer to it than the waypoint spacing
      EXPECT_GT(r.intent.target.point.x(), test::kRingCenter.x());
    } else {
      ASSERT_EQ(r.intent.path.waypoints.size(), 1u);
      EXPECT_LT((r.intent.path.waypoints[0] - test::kRingCenter).norm(), 0.1);
    }
    // the path crosses the ring's plane inside the hole, with 0.3 m to spare
    for (std::size_t i = 0; i + 1 < r.intent.path.path.size(); ++i) {
      const Eigen::Vector3d a = r.intent.path.path[i], b = r.intent.path.path[i + 1];
      if ((a.x() - 3.0) * (b.x() - 3.0) > 0.0) continue;
      const Eigen::Vector3d c = a + (b - a) * (3.0 - a.x()) / (b.x() - a.x());
      EXPECT_LT(std::abs(c.y() - test::kRingCenter.y()), 0.5 * test::kRingHole - 0.3);
      EXPECT_LT(std::abs(c.z() - test::kRingCenter.z()), 0.5 * test::kRingHole - 0.3);
    }
  }
}

TEST(TopologicalPath, AnEmptySceneGivesAStraightPathToThePerceptionRange) {
  const Eigen::Vector3d look(4.0, 1.0, 1.5);
  const IntentRun r = intentLookingAt(test::emptyScene(), look);
  EXPECT_TRUE(r.intent.topology.clusters.empty()) << "the floor is ground, not an obstacle";
  EXPECT_TRUE(r.intent.path.waypoints.empty());
  ASSERT_EQ(r.intent.path.path.size(), 2u);
  EXPECT_EQ(r.intent.path.path[0], kDronePosition);
  const Eigen::Vector3d expected = kDronePosition + 4.5 * (look - kDronePosition).normalized();
  EXPECT_LT((r.intent.target.point - expected).norm(), 1e-6);
  EXPECT_GT(r.intent.topology.visited, 0);
}

TEST(TopologicalPath, WithoutGroundRemovalTheFloorJoinsThePillars) {
  // The reason ground removal is on by default: every pillar stands on the floor.
  IntentConfig config;
  config.topology.ground_height.reset();
  const IntentRun r = intentLookingAt(test::twoPillars(), {3.0, 0.0, 1.0}, nullptr, config);
  ASSERT_FALSE(r.intent.topology.clusters.empty());
  EXPECT_EQ(r.intent.topology.clusters[0].role, ClusterRole::kHit);  // floor + pillars, one box
  EXPECT_EQ(countRole(r.intent.topology, ClusterRole::kMargin2), 0);
}

TEST(TopologicalPath, HolesNoiseAndSpeckleDoNotChangeTheAnswer) {
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt(kDronePosition);
  for (unsigned seed = 1; seed <= 6; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    geometry::DepthImage gap = test::renderDepth(test::twoPillars(), cam, pose);
    test::corruptDepth(gap, seed, 0.15, 0.005, 0.01);  // 15 % holes, 0.5 cm at 1 m, 1 % speckle
    const IntentRun r = intentLookingAt(test::twoPillars(), {3.0, 0.0, 1.0}, &gap);
    EXPECT_TRUE(r.intent.topology.found_margin2);
    EXPECT_EQ(countRole(r.intent.topology, ClusterRole::kHit), 0);
    ASSERT_EQ(r.intent.path.waypoints.size(), 1u);
    EXPECT_NEAR(r.intent.path.waypoints[0].y(), 0.0, 0.02);
    EXPECT_NEAR(r.intent.path.waypoints[0].x(), 3.0 - M_PI * kPillarRadius / 4.0, 0.1);

    geometry::DepthImage beside = test::renderDepth(test::twoPillars(), cam, pose);
    test::corruptDepth(beside, 100 + seed, 0.15, 0.005, 0.01);
    const IntentRun b = intentLookingAt(test::twoPillars(), {3.0, 1.5, 1.0}, &beside);
    EXPECT_FALSE(b.intent.topology.found_margin2);
    ASSERT_EQ(countRole(b.intent.topology, ClusterRole::kMargin1), 1);
    EXPECT_NEAR(findRole(b.intent.topology, ClusterRole::kMargin1)->center.y(), kLeftPillar.y(),
                0.08);
    for (const Cluster& c : b.intent.topology.clusters)
      EXPECT_GT(c.area, TopologicalPathConfig{}.min_cluster_area);
  }
}

TEST(TopologicalPath, TheSearchStopsAtTheSecondMargin) {
  // A third pillar far to the left: found only if the BFS went on after c_m2.
  traj::AnalyticDistanceField w = test::twoPillars();
  w.cylinders.push_back({Eigen::Vector2d(3.0, 2.2), kPillarRadius, 0.0, 3.0});
  const IntentRun r = intentLookingAt(w, {3.0, 0.0, 1.0});
  EXPECT_TRUE(r.intent.topology.found_margin2);
  EXPECT_EQ(r.intent.topology.clusters.size(), 2u);
  for (const Cluster& c : r.intent.topology.clusters) EXPECT_LT(std::abs(c.center.y()), 1.0);
  // ... while the whole image is searched when no merge holds the gaze
  const IntentRun full = intentLookingAt(test::emptyScene(), {3.0, 0.0, 1.0});
  EXPECT_EQ(full.intent.topology.visited, 320 * 240);
}

TEST(TopologicalPath, StrideOneAgreesWithTheDefault) {
  IntentConfig fine;
  fine.topology.pixel_stride = 1;
  const IntentRun r = intentLookingAt(test::twoPillars(), {3.0, 0.0, 1.0}, nullptr, fine);
  EXPECT_TRUE(r.intent.topology.found_margin2);
  ASSERT_EQ(r.intent.path.waypoints.size(), 1u);
  EXPECT_NEAR(r.intent.path.waypoints[0].y(), 0.0, 0.02);
}

// DBSCAN in 3-D, not in the image: a thin pole 1 m in front of a wall hides a strip of it narrower
// than eps, so the wall on both sides is one cluster though no pixel of one side touches the
// other; the pole is a cluster of its own.
TEST(TopologicalPath, AThinPoleDoesNotSplitTheWallBehindIt) {
  traj::AnalyticDistanceField w = test::emptyScene();
  const double wall_x = kDronePosition.x() + 3.0, pole_x = kDronePosition.x() + 2.0;
  w.boxes.push_back({Eigen::Vector3d(wall_x, -10, 0), Eigen::Vector3d(wall_x + 0.2, 10, 4)});
  // 4 cm wide: 8 samples of the image at 2 m, a shadow of 6 cm on the wall (eps: 20 cm)
  w.boxes.push_back({Eigen::Vector3d(pole_x, kDronePosition.y() - 0.02, 0),
                     Eigen::Vector3d(pole_x + 0.04, kDronePosition.y() + 0.02, 4)});
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt(kDronePosition);
  const geometry::DepthImage depth = test::renderDepth(w, cam, pose);
  TopologicalPathGenerator generator;
  const Eigen::Vector3d look = kDronePosition + Eigen::Vector3d(3.0, 1.0, 0.0);  // the wall, left
  const TopologyClusters& found =
      generator.generate(depth, cam, pose, test::pixelOf(look, cam, pose));
  const Eigen::Vector2d pole_pixel =
      test::pixelOf({pole_x, kDronePosition.y(), kDronePosition.z()}, cam, pose);
  const Cluster* wall = nullptr;
  const Cluster* pole = nullptr;
  for (const Cluster& c : found.clusters) {
    if (c.center.x() > wall_x - 0.1) wall = &c;
    if (std::abs(c.center.x() - pole_x - 0.02) < 0.05) pole = &c;
  }
  ASSERT_NE(wall, nullptr);
  EXPECT_EQ(wall->role, ClusterRole::kHit);
  // The wall's one cluster spans the image on both sides of the pole.
  EXPECT_LT(wall->bbox(0), pole_pixel.x() - 50);
  EXPECT_GT(wall->bbox(2), pole_pixel.x() + 50);
  EXPECT_NEAR(wall->center.y(), kDronePosition.y(), 0.1);  // its centre: behind the pole
  ASSERT_NE(pole, nullptr);
  EXPECT_NE(pole->role, ClusterRole::kHit);
}

TEST(TopologicalPath, RejectsBadInput) {
  TopologicalPathConfig bad;
  bad.eps = -1.0;
  EXPECT_EQ(validate(bad), "eps: must be positive");
  EXPECT_THROW(TopologicalPathGenerator{bad}, std::invalid_argument);
  bad = {};
  bad.min_points = 0;
  EXPECT_NE(validate(bad).find("min_points"), std::string::npos);
  TopologicalPathGenerator gen;
  const geometry::CameraModel cam;
  const geometry::DepthImage small(320, 240);
  EXPECT_THROW(gen.generate(small, cam, {}, {10, 10}), std::invalid_argument);
  const geometry::DepthImage depth(640, 480);
  EXPECT_THROW(gen.generate(depth, cam, {}, {700, 10}), std::invalid_argument);
  EXPECT_THROW(gen.generate(depth, cam, {}, {NAN, 10}), std::invalid_argument);
}

TEST(TopologicalPath, WaypointsAreMergedAndClippedToTheSegment) {
  std::vector<Cluster> c(4);
  c[0].center = {1.0, 0.5, 0.0};   // t = 1.0
  c[1].center = {1.2, -0.5, 0.0};  // t = 1.2: merged with the first
  c[2].center = {0.1, 0.0, 0.0};   // t = 0.1: too close to the start
  c[3].center = {3.9, 0.0, 0.0};   // t = 3.9: too close to the target at 4
  const TopologicalPath p = topologicalPath(c, Eigen::Vector3d::Zero(), {2, 0, 0}, {4, 0, 0}, 0.3);
  ASSERT_EQ(p.waypoints.size(), 1u);
  EXPECT_LT((p.waypoints[0] - Eigen::Vector3d(1.1, 0, 0)).norm(), 1e-12);
  ASSERT_EQ(p.path.size(), 3u);
  EXPECT_EQ(p.path.back(), Eigen::Vector3d(4, 0, 0));
}

}  // namespace
}  // namespace gpa::intent
