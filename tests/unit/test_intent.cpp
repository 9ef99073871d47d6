// The local target, the throttle, the RC-only direction and the whole gaze intent through two
// different cameras, against geometry worked out by hand: a sphere on the ray and its analytic
// distance field, stick deflections at known headings, an FPV camera offset from the depth camera.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "common/intent_scenes.hpp"
#include "planner/intent/intent.hpp"

namespace gpa::intent {
namespace {

const Ray3 kAlongX{Eigen::Vector3d(0, 0, 1), Eigen::Vector3d::UnitX()};

TEST(LocalTarget, SitsAtThePerceptionRangeOnAFreeRay) {
  const LocalTarget t = localTarget(kAlongX, std::nullopt, {});
  EXPECT_FALSE(t.moved);
  EXPECT_TRUE(t.clear);
  EXPECT_DOUBLE_EQ(t.range, 4.5);
  EXPECT_EQ(t.point, Eigen::Vector3d(4.5, 0, 1));
  LocalTargetConfig c;
  c.perception_range = 3.0;
  EXPECT_EQ(localTarget(kAlongX, std::nullopt, c).point, Eigen::Vector3d(3.0, 0, 1));
}

TEST(LocalTarget, StandsOffASurfaceTheRayMeets) {
  LocalTarget t = localTarget(kAlongX, 3.0, {});
  EXPECT_TRUE(t.moved);
  EXPECT_DOUBLE_EQ(t.range, 3.0 - 0.8);
  t = localTarget(kAlongX, 0.9, {});  // never closer than min_range
  EXPECT_DOUBLE_EQ(t.range, 0.5);
  t = localTarget(kAlongX, 5.4, {});  // beyond range + standoff: no effect
  EXPECT_FALSE(t.moved);
  EXPECT_DOUBLE_EQ(t.range, 4.5);
}

TEST(LocalTarget, TheMapStopsTheRayAndKeepsTheClearance) {
  // A sphere the depth image did not show (say, from the prior map) on the ray at x = 3.
  traj::AnalyticDistanceField field;
  field.spheres.push_back({Eigen::Vector3d(3.0, 0.0, 1.0), 0.5});
  LocalTargetConfig c;
  c.pass_shift = 0.0;  // the 1 m ball would be passed with the default 1 m (next test)
  const LocalTarget t = localTarget(kAlongX, std::nullopt, c, &field);
  EXPECT_TRUE(t.moved);
  EXPECT_TRUE(t.clear);
  // the ray meets the surface (distance < 0.1) at x in (2.4, 2.5]: stand off 0.8 from there, then
  // the 0.4 m clearance holds already (x <= 1.7 is 0.8 m from the sphere)
  EXPECT_GT(t.range, 2.4 - c.standoff - 1e-9);
  EXPECT_LE(t.range, 2.5 - c.standoff + 1e-9);
  EXPECT_GE(field.evaluate(t.point, 0.0).distance, c.clearance);
  // a sphere beside the ray: the target walks back until it keeps the clearance
  traj::AnalyticDistanceField beside;
  beside.spheres.push_back({Eigen::Vector3d(4.5, 0.5, 1.0), 0.3});
  const LocalTarget b = localTarget(kAlongX, std::nullopt, c, &beside);
  EXPECT_TRUE(b.moved);
  const double d = beside.evaluate(b.point, 0.0).distance;
  EXPECT_GE(d, c.clearance);
  EXPECT_LT(beside.evaluate(b.point + c.step * kAlongX.direction, 0.0).distance, c.clearance);
  // a wall 0.15 m beside the whole ray (not met, nearer than the clearance): no point of the ray
  // is clear; the nearest clear point to the standoff point (4.5 m) lies 0.25 m off the ray,
  // away from the wall (0.15 + 0.25 = 0.4 m)
  traj::AnalyticDistanceField wall;
  wall.boxes.push_back({Eigen::Vector3d(-5, 0.15, -5), Eigen::Vector3d(5, 5, 5)});
  const LocalTarget w = localTarget(kAlongX, std::nullopt, c, &wall);
  EXPECT_TRUE(w.clear);
  EXPECT_TRUE(w.shifted);
  EXPECT_GE(wall.evaluate(w.point, 0.0).distance, c.clearance);
  EXPECT_NEAR(w.point.x(), c.perception_range, 1e-9);
  EXPECT_NEAR(w.point.y(), -0.25, c.step + 1e-9);
  EXPECT_NEAR(w.point.z(), 1.0, 1e-9);
  // without the shift: min_range, not clear
  LocalTargetConfig no_shift = c;
  no_shift.max_shift = 0.0;
  const LocalTarget n = localTarget(kAlongX, std::nullopt, no_shift, &wall);
  EXPECT_FALSE(n.clear);
  EXPECT_FALSE(n.shifted);
  EXPECT_DOUBLE_EQ(n.range, no_shift.min_range);
  // boxed in (the wall on every side within the shift): not clear
  traj::AnalyticDistanceField box;
  box.boxes.push_back({Eigen::Vector3d(-5, 0.15, -5), Eigen::Vector3d(5, 5, 5)});
  box.boxes.push_back({Eigen::Vector3d(-5, -5, -5), Eigen::Vector3d(5, -0.15, 5)});
  EXPECT_FALSE(localTarget(kAlongX, std::nullopt, c, &box).clear);
}

// v of Eq. 3 is where the free ray ends: at the perception range, or where a surface that stops
// the ray begins (the depth image's or the map's); the standoff, the clearance's walk back and a
// shift off the ray move only the trajectory's end.
TEST(LocalTarget, TheVisibilityTargetIsTheEndOfTheFreeRay) {
  const LocalTarget free = localTarget(kAlongX, std::nullopt, {});
  EXPECT_EQ(free.visibility_point, free.point);
  EXPECT_DOUBLE_EQ(free.visibility_range, 4.5);
  const LocalTarget wall = localTarget(kAlongX, 3.0, {});  // the depth image's surface at 3 m
  EXPECT_DOUBLE_EQ(wall.range, 2.2);
  EXPECT_DOUBLE_EQ(wall.visibility_range, 3.0);
  EXPECT_EQ(wall.visibility_point, Eigen::Vector3d(3.0, 0, 1));
  EXPECT_DOUBLE_EQ(localTarget(kAlongX, 0.9, {}).visibility_range, 0.9);  // nearer than min_range
  EXPECT_DOUBLE_EQ(localTarget(kAlongX, 5.4, {}).visibility_range, 4.5);  // beyond the range
  LocalTargetConfig c;
  c.pass_shift = 0.0;
  traj::AnalyticDistanceField sphere;  // the map's surface met at x in (2.4, 2.5]
  sphere.spheres.push_back({Eigen::Vector3d(3.0, 0.0, 1.0), 0.5});
  const LocalTarget s = localTarget(kAlongX, std::nullopt, c, &sphere);
  EXPECT_GT(s.visibility_range, 2.4 - 1e-9);
  EXPECT_LE(s.visibility_range, 2.5 + 1e-9);
  EXPECT_NEAR(s.visibility_range - s.range, c.standoff, 1e-9);
  traj::AnalyticDistanceField beside;  // not met: the end walks back, v stays at the range
  beside.spheres.push_back({Eigen::Vector3d(4.5, 0.5, 1.0), 0.3});
  const LocalTarget b = localTarget(kAlongX, std::nullopt, c, &beside);
  EXPECT_LT(b.range, 4.5);
  EXPECT_DOUBLE_EQ(b.visibility_range, 4.5);
  traj::AnalyticDistanceField grazing;  // the end shifted off the ray, v on it
  grazing.boxes.push_back({Eigen::Vector3d(-5, 0.15, -5), Eigen::Vector3d(5, 5, 5)});
  const LocalTarget g = localTarget(kAlongX, std::nullopt, c, &grazing);
  ASSERT_TRUE(g.shifted);
  EXPECT_EQ(g.visibility_point, Eigen::Vector3d(4.5, 0, 1));
}

TEST(LocalTarget, PassesANarrowObstacleButNotAWallOrTheFloor) {
  LocalTargetConfig c;
  // A pillar 0.2 m square on the ray, its face at x = 2: 0.4 m to the side of the face keeps
  // pass_clearance (0.1 + 0.3), within the default pass_shift (1 m). Whether the depth image shows
  // it or only the map does, the target stays at the perception range behind it.
  traj::AnalyticDistanceField pillar;
  pillar.boxes.push_back({Eigen::Vector3d(2.0, -0.1, -5), Eigen::Vector3d(2.2, 0.1, 5)});
  for (const std::optional<double> surface :
       {std::optional<double>(2.0), std::optional<double>()}) {
    const LocalTarget t = localTarget(kAlongX, surface, c, &pillar);
    EXPECT_FALSE(t.moved);
    EXPECT_TRUE(t.clear);
    EXPECT_GE(t.passed, 1);
    EXPECT_DOUBLE_EQ(t.range, c.perception_range);
    EXPECT_EQ(t.point, Eigen::Vector3d(4.5, 0, 1));
  }
  // A pillar that needs more than pass_shift (0.3 m across: 0.45 m aside) with pass_shift 0.4:
  // stopped 0.8 m in front of its face.
  LocalTargetConfig narrow = c;
  narrow.pass_shift = 0.4;
  traj::AnalyticDistanceField wider;
  wider.boxes.push_back({Eigen::Vector3d(2.0, -0.15, -5), Eigen::Vector3d(2.3, 0.15, 5)});
  // Stopped 0.8 m in front of a face at x = 2, nothing passed.
  auto expectStoppedAtTheFace = [&](const LocalTarget& target, const char* what) {
    EXPECT_TRUE(target.moved) << what;
    EXPECT_EQ(target.passed, 0) << what;
    EXPECT_NEAR(target.range, 2.0 - c.standoff, 1e-9) << what;
  };
  LocalTarget t = localTarget(kAlongX, 2.0, narrow, &wider);
  expectStoppedAtTheFace(t, "0.3 m pillar, pass_shift 0.4");
  // With the default, an obstacle 1.6 m across (0.8 + 0.3 m aside): stopped too.
  traj::AnalyticDistanceField broad;
  broad.boxes.push_back({Eigen::Vector3d(2.0, -0.8, -5), Eigen::Vector3d(2.3, 0.8, 5)});
  t = localTarget(kAlongX, 2.0, c, &broad);
  expectStoppedAtTheFace(t, "1.6 m obstacle");
  // ... but 1.2 m across (0.6 + 0.3 m aside) is passed.
  traj::AnalyticDistanceField pair;
  pair.boxes.push_back({Eigen::Vector3d(2.0, -0.6, -5), Eigen::Vector3d(2.3, 0.6, 5)});
  t = localTarget(kAlongX, 2.0, c, &pair);
  EXPECT_FALSE(t.moved);
  EXPECT_GE(t.passed, 1);
  // A wall 6 m wide: stopped in front of it, from the depth image or from the map alone.
  traj::AnalyticDistanceField wall;
  wall.boxes.push_back({Eigen::Vector3d(2.0, -3, -5), Eigen::Vector3d(2.2, 3, 5)});
  t = localTarget(kAlongX, 2.0, c, &wall);
  expectStoppedAtTheFace(t, "6 m wall");
  t = localTarget(kAlongX, std::nullopt, c, &wall);
  EXPECT_TRUE(t.moved);
  EXPECT_LT(t.range, 2.0 - c.standoff + 1e-9);
  EXPECT_GT(t.range, 2.0 - c.surface_distance - c.standoff - c.step - 1e-9);
  // pass_shift 0: the pillar stops the ray too.
  LocalTargetConfig never = c;
  never.pass_shift = 0.0;
  t = localTarget(kAlongX, 2.0, never, &pillar);
  EXPECT_EQ(t.passed, 0);
  EXPECT_NEAR(t.range, 2.0 - c.standoff, 1e-9);
  // The floor, met 2 m down a ray 30 degrees below the horizon: no left or right gets off it.
  traj::AnalyticDistanceField floor;
  floor.boxes.push_back({Eigen::Vector3d(-10, -10, -5), Eigen::Vector3d(10, 10, 0)});
  const Ray3 down{Eigen::Vector3d(0, 0, 1),
                  Eigen::Vector3d(std::cos(M_PI / 6), 0, -std::sin(M_PI / 6))};
  t = localTarget(down, 2.0, c, &floor);
  EXPECT_EQ(t.passed, 0);
  EXPECT_TRUE(t.moved);
  EXPECT_LE(t.range, 2.0 - c.standoff + 1e-9);
  EXPECT_GE(floor.evaluate(t.point, 0.0).distance, c.clearance);
}

TEST(LocalTarget, RejectsBadConfig) {
  LocalTargetConfig c;
  c.min_range = 9.0;
  EXPECT_EQ(validate(c), "min_range: must lie in [0, perception_range]");
  c = {};
  c.standoff = NAN;
  EXPECT_EQ(validate(c), "standoff: must not be negative");
  c = {};
  c.pass_shift = -0.1;
  EXPECT_EQ(validate(c), "pass_shift: must not be negative");
  c = {};
  c.pass_clearance = NAN;
  EXPECT_EQ(validate(c), "pass_clearance: must not be negative");
}

TEST(Throttle, MapsToTheDesiredSpeedWithADeadZone) {
  EXPECT_DOUBLE_EQ(desiredSpeed(0.0), 0.0);
  EXPECT_DOUBLE_EQ(desiredSpeed(0.049), 0.0);
  EXPECT_DOUBLE_EQ(desiredSpeed(1.0), 2.0);
  EXPECT_NEAR(desiredSpeed(0.525), 1.0, 1e-12);  // halfway between the dead zone and full
  EXPECT_THROW(desiredSpeed(1.01), std::invalid_argument);
  EXPECT_THROW(desiredSpeed(-0.1), std::invalid_argument);
  EXPECT_THROW(desiredSpeed(NAN), std::invalid_argument);
}

TEST(RcIntent, SticksGiveTheDirectionRelativeToTheHeading) {
  const geometry::Pose yaw90 = test::poseAt({1, 2, 1}, M_PI / 2);  // heading +y
  auto dir = [&](double roll, double pitch, double climb) {
    return *rcDirection({roll, pitch, climb}, yaw90);
  };
  EXPECT_LT((dir(0, 1, 0) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);  // forward
  EXPECT_LT((dir(1, 0, 0) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-12);  // right of +y is +x
  EXPECT_LT((dir(0, 0, 1) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-12);  // up
  EXPECT_LT((dir(-0.5, 0.5, 0) - Eigen::Vector3d(-1, 1, 0).normalized()).norm(), 1e-12);
  // the heading ignores pitch and roll of the body
  geometry::Pose tilted = yaw90;
  tilted.orientation =
      tilted.orientation * Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()));
  EXPECT_LT((*rcDirection({0, 1, 0}, tilted) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  EXPECT_FALSE(rcDirection({0.05, 0.05, 0}, yaw90).has_value());  // inside the dead zone
  EXPECT_THROW(rcDirection({0, 1.5, 0}, yaw90), std::invalid_argument);
  EXPECT_THROW(rcDirection({NAN, 0, 0}, yaw90), std::invalid_argument);
}

TEST(RcIntent, AHeldCommandKeepsItsFrameWhileTheDroneTurns) {
  RcFrameHold hold;  // frame_hold 0.2
  // Forward and to the right at heading 0: about heading 0.
  EXPECT_EQ(hold.update({0.5, 1, 0}, 0.0), 0.0);
  // The drone has turned 0.3 rad; the stick moved by 0.05 (within 0.2): still the same command.
  EXPECT_EQ(hold.update({0.45, 1, 0}, 0.3), 0.0);
  // Moved by 0.3 from where the command began: a new one, about the heading of its moment.
  EXPECT_EQ(hold.update({0.2, 1, 0}, 0.4), 0.4);
  EXPECT_EQ(hold.update({0.2, 1, 0}, 0.6), 0.4);
  // Back to centre ends it; the next one begins at its own moment.
  EXPECT_EQ(hold.update({0.02, 0, 0}, 0.5), 0.5);
  EXPECT_EQ(hold.update({0.45, 1, 0}, 0.7), 0.7);
  hold.reset();
  EXPECT_EQ(hold.update({0.45, 1, 0}, 0.9), 0.9);
  // frame_hold 0: always about the drone's heading now.
  RcIntentConfig turning;
  turning.frame_hold = 0.0;
  RcFrameHold follow(turning);
  EXPECT_EQ(follow.update({0.5, 1, 0}, 0.0), 0.0);
  EXPECT_EQ(follow.update({0.5, 1, 0}, 0.3), 0.3);
  RcIntentConfig bad;
  bad.frame_hold = -0.1;
  EXPECT_EQ(validate(bad), "frame_hold: must lie in [0, 2]");
  EXPECT_THROW(RcFrameHold{bad}, std::invalid_argument);

  // Closed loop, by hand: a drone that yaws towards where it flies (1 rad/s per rad of error),
  // the sticks held forward and right. Held, the world direction is the command's from the
  // start: atan2(-0.5, 1). About the turning heading, it turns for as long as the stick is held.
  struct Flown {
    Eigen::Vector3d direction;
    double heading;  // unwrapped
  };
  auto fly = [](RcFrameHold& frame) {
    Flown f{Eigen::Vector3d::UnitX(), 0.0};
    for (int k = 0; k < 1000; ++k) {  // 10 s at 100 Hz
      f.direction = *rcDirection({0.5, 1, 0}, frame.update({0.5, 1, 0}, f.heading));
      f.heading += 0.01 * std::remainder(std::atan2(f.direction.y(), f.direction.x()) - f.heading,
                                         2.0 * M_PI);
    }
    return f;
  };
  RcFrameHold held;
  const Flown h = fly(held);
  EXPECT_LT((h.direction - Eigen::Vector3d(1, -0.5, 0).normalized()).norm(), 1e-12);
  EXPECT_NEAR(h.heading, std::atan2(-0.5, 1.0), 1e-3);  // the drone has turned to face it
  RcFrameHold unheld(turning);
  EXPECT_LT(fly(unheld).heading, -M_PI);  // more than half a turn in 10 s, and still turning

  // The estimator reads the sticks about the heading it is given, not the pose's.
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt(test::kDronePosition);
  const geometry::DepthImage depth = test::renderDepth(test::twoPillars(), cam, pose);
  const Intent i = IntentEstimator().fromRc({0, 1, 0}, cam, pose, depth, nullptr, M_PI / 2);
  ASSERT_TRUE(i.valid);
  EXPECT_LT((i.ray.direction - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_THROW(rcDirection({0, 1, 0}, NAN), std::invalid_argument);
}

TEST(RcIntent, TheBaselineFliesStraightAlongTheSticksAndStopsShortOfObstacles) {
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt(test::kDronePosition);
  const geometry::DepthImage depth = test::renderDepth(test::twoPillars(), cam, pose);
  IntentEstimator estimator;
  // forward: straight into the gap, nothing in range on the ray
  Intent i = estimator.fromRc({0, 1, 0}, cam, pose, depth);
  ASSERT_TRUE(i.valid);
  ASSERT_EQ(i.path.path.size(), 2u);
  EXPECT_LT((i.target.point - Eigen::Vector3d(4.5, 0, 1)).norm(), 1e-9);
  EXPECT_TRUE(i.topology.clusters.empty());
  // toward the left pillar's axis: the ray meets its surface at 3 - r - ... and stops short
  const Eigen::Vector3d to_pillar =
      (Eigen::Vector3d(test::kLeftPillar.x(), test::kLeftPillar.y(), 1.0) - test::kDronePosition);
  const double heading = std::atan2(to_pillar.y(), to_pillar.x());
  i = estimator.fromRc({-std::sin(heading), std::cos(heading), 0}, cam, pose, depth);
  ASSERT_TRUE(i.valid);
  const double surface = to_pillar.norm() - test::kPillarRadius;
  EXPECT_TRUE(i.target.moved);
  EXPECT_NEAR(i.target.range, surface - 0.8, 0.01);
  EXPECT_FALSE(estimator.fromRc({}, cam, pose, depth).valid);
  EXPECT_EQ(estimator.fromRc({}, cam, pose, depth).reason, "sticks centred");
}

TEST(GazeIntent, ThroughAnOffsetFpvCameraTheTargetStaysOnTheFpvGazeRay) {
  // An FPV camera 5 cm above and 3 cm left of the depth camera, pitched down 4 degrees, with a
  // wider lens: the operator looks through the gap in the FPV image.
  geometry::CameraModel fpv;
  fpv.intrinsics = {800, 600, 400.0, 400.0, 399.5, 299.5};
  fpv.body_from_camera.translation() = Eigen::Vector3d(0.05, 0.03, 0.05);
  fpv.body_from_camera.linear() =
      Eigen::AngleAxisd(4.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      geometry::defaultBodyFromCamera().linear();
  const geometry::CameraModel depth_cam;
  const geometry::Pose pose = test::poseAt(test::kDronePosition, 0.05);
  const geometry::DepthImage depth = test::renderDepth(test::twoPillars(), depth_cam, pose);
  FilteredGaze gaze;
  gaze.state = GazeState::kFixating;
  gaze.pixel = test::pixelOf({3.0, 0.0, 1.0}, fpv, pose);
  IntentEstimator estimator;
  const Intent i = estimator.fromGaze(gaze, fpv, depth_cam, pose, depth);
  ASSERT_TRUE(i.valid && i.topology_ran);
  EXPECT_TRUE(i.topology.found_margin2);
  // the target: on the FPV gaze ray, 4.5 m from the FPV camera
  const Ray3 ray = gazeRay(gaze.pixel, fpv, pose);
  EXPECT_LT((i.target.point - (ray.origin + 4.5 * ray.direction)).norm(), 1e-9);
  // g_D: where the depth camera sees the FPV ray's end
  EXPECT_LT(
      (i.registration.depth_pixel - test::pixelOf(i.registration.point_world, depth_cam, pose))
          .norm(),
      1e-6);
  ASSERT_EQ(i.path.waypoints.size(), 1u);
  EXPECT_NEAR(i.path.waypoints[0].y(), 0.0, 0.05);
  // lost gaze: no intent, and why
  gaze.state = GazeState::kLost;
  const Intent lost = estimator.fromGaze(gaze, fpv, depth_cam, pose, depth);
  EXPECT_FALSE(lost.valid);
  EXPECT_EQ(lost.reason, "gaze lost");
  // a fixation off the FPV image (the tracker sees the operator look away from the video)
  const Eigen::Vector2d on_gap = gaze.pixel;
  gaze.state = GazeState::kFixating;
  gaze.pixel = {-40.0, 300.0};
  const Intent away = estimator.fromGaze(gaze, fpv, depth_cam, pose, depth);
  EXPECT_FALSE(away.valid);
  EXPECT_EQ(away.reason, "gaze off the FPV image");
  // the depth image must match the depth camera
  gaze.pixel = on_gap;
  EXPECT_THROW(estimator.fromGaze(gaze, fpv, depth_cam, pose, geometry::DepthImage(320, 240)),
               std::invalid_argument);
}

TEST(GazeIntent, TheGazeOutsideTheDepthImageStillGivesATarget) {
  // The FPV camera sees wider than the depth camera: gaze at the FPV image's edge.
  geometry::CameraModel fpv;
  fpv.intrinsics = {640, 480, 200.0, 200.0, 319.5, 239.5};
  const geometry::CameraModel depth_cam;
  const geometry::Pose pose = test::poseAt(test::kDronePosition);
  const geometry::DepthImage depth = test::renderDepth(test::emptyScene(), depth_cam, pose);
  FilteredGaze gaze;
  gaze.state = GazeState::kFixating;
  gaze.pixel = {5.0, 240.0};
  IntentEstimator estimator;
  const Intent i = estimator.fromGaze(gaze, fpv, depth_cam, pose, depth);
  ASSERT_TRUE(i.valid);
  EXPECT_FALSE(i.topology_ran);
  EXPECT_FALSE(i.registration.in_depth_image);
  ASSERT_EQ(i.path.path.size(), 2u);
  EXPECT_NEAR(i.target.range, 4.5, 1e-12);
}

TEST(IntentConfig, OnePerceptionRangeForAll) {
  IntentConfig c;
  c.setPerceptionRange(0.3, 3.5);
  EXPECT_EQ(c.registration.max_range, 3.5);
  EXPECT_EQ(c.topology.max_depth, 3.5);
  EXPECT_EQ(c.target.perception_range, 3.5);
  EXPECT_EQ(c.topology.min_depth, 0.3);
  EXPECT_TRUE(validate(c).empty());
  c.topology.eps = 0.0;
  EXPECT_EQ(validate(c), "topology.eps: must be positive");
  EXPECT_THROW(IntentEstimator{c}, std::invalid_argument);
}

}  // namespace
}  // namespace gpa::intent
