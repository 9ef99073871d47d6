// The FPV overlay's paths against geometry worked out by hand: the default FPV camera looks along
// the body's x axis (camera z = body x, camera x = -body y, camera y = -body z), and a point
// (x, y, z) in the camera frame lands on pixel (fx x / z + cx, fy y / z + cy).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "server/onboard/session/fpv_overlay.hpp"

namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;
using gpa::session::projectPolyline;

constexpr double kFx = 387.229, kCx = 319.5, kCy = 239.5;  // the default intrinsics

// The camera of a drone at `position` with yaw `yaw` (rad about the world's z).
Eigen::Isometry3d cameraFromWorld(const gpa::geometry::CameraModel& camera,
                                  const Vector3d& position, double yaw) {
  gpa::geometry::Pose pose;
  pose.position = position;
  pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
  return (pose.worldFromBody() * camera.body_from_camera).inverse();
}

void expectPixel(const Vector2d& px, double u, double v) {
  EXPECT_NEAR(px.x(), u, 1e-9);
  EXPECT_NEAR(px.y(), v, 1e-9);
}

TEST(FpvOverlay, AStraightPathAheadLandsOnThePinholePixels) {
  const gpa::geometry::CameraModel camera;
  // Drone at the origin, yaw 0: world (x, y, z) is camera (-y, -z, x).
  const std::vector<Vector3d> path = {{2.0, 0.5, -0.2}, {4.0, 0.5, -0.2}, {6.0, -0.3, 0.4}};
  const auto pieces = projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), path);
  ASSERT_EQ(pieces.size(), 1u);
  ASSERT_EQ(pieces[0].size(), 3u);
  expectPixel(pieces[0][0], kFx * -0.5 / 2.0 + kCx, kFx * 0.2 / 2.0 + kCy);
  expectPixel(pieces[0][1], kFx * -0.5 / 4.0 + kCx, kFx * 0.2 / 4.0 + kCy);
  expectPixel(pieces[0][2], kFx * 0.3 / 6.0 + kCx, kFx * -0.4 / 6.0 + kCy);
}

TEST(FpvOverlay, ATurnedDroneSeesAlongItsHeading) {
  const gpa::geometry::CameraModel camera;
  // Yaw 90 degrees: the body's x is the world's y, its y the world's -x. A point 3 m ahead along
  // world y, 0.5 m to the world's +x (the drone's right) and 0.25 m below the drone.
  const Vector3d drone(1.0, 2.0, 1.0);
  const std::vector<Vector3d> path = {drone + Vector3d(0.5, 3.0, -0.25)};
  const auto pieces =
      projectPolyline(camera, cameraFromWorld(camera, drone, std::numbers::pi / 2), path);
  ASSERT_EQ(pieces.size(), 1u);
  ASSERT_EQ(pieces[0].size(), 1u);
  expectPixel(pieces[0][0], kFx * 0.5 / 3.0 + kCx, kFx * 0.25 / 3.0 + kCy);
}

TEST(FpvOverlay, APathFromTheCameraIsCutAtTheNearPlane) {
  const gpa::geometry::CameraModel camera;
  // From beside the camera (depth 0) to 2 m ahead, 0.5 m to the left: camera x = -0.5, y = 0,
  // z from 0 to 2. Unclipped, the first point has no pixel and points near it run off to -inf.
  const std::vector<Vector3d> path = {{0.0, 0.5, 0.0}, {2.0, 0.5, 0.0}};
  const auto pieces =
      projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), path, 0.3);
  ASSERT_EQ(pieces.size(), 1u);
  ASSERT_EQ(pieces[0].size(), 2u);
  expectPixel(pieces[0][0], kFx * -0.5 / 0.3 + kCx, kCy);  // exactly on the plane z = 0.3
  expectPixel(pieces[0][1], kFx * -0.5 / 2.0 + kCx, kCy);
}

TEST(FpvOverlay, APathThatPassesBehindSplitsIntoTwoPieces) {
  const gpa::geometry::CameraModel camera;
  // Ahead at x = 2, behind at x = -1, ahead again at x = 3, all 1 m to the right (camera x = 1).
  const std::vector<Vector3d> path = {{2.0, -1.0, 0.0}, {-1.0, -1.0, 0.0}, {3.0, -1.0, 0.0}};
  const auto pieces =
      projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), path, 0.5);
  ASSERT_EQ(pieces.size(), 2u);
  ASSERT_EQ(pieces[0].size(), 2u);
  ASSERT_EQ(pieces[1].size(), 2u);
  expectPixel(pieces[0][0], kFx * 1.0 / 2.0 + kCx, kCy);
  expectPixel(pieces[0][1], kFx * 1.0 / 0.5 + kCx, kCy);  // leaves at the plane
  expectPixel(pieces[1][0], kFx * 1.0 / 0.5 + kCx, kCy);  // comes back at the plane
  expectPixel(pieces[1][1], kFx * 1.0 / 3.0 + kCx, kCy);
}

TEST(FpvOverlay, APathBehindTheCameraGivesNoPiece) {
  const gpa::geometry::CameraModel camera;
  const std::vector<Vector3d> behind = {{-1.0, 0.0, 0.0}, {-3.0, 1.0, 0.5}, {0.1, 0.0, 0.0}};
  EXPECT_TRUE(
      projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), behind, 0.3).empty());
  EXPECT_TRUE(projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), {}).empty());
}

TEST(FpvOverlay, EveryProjectedPointLiesOnTheImageOrItsPinholeLine) {
  // A sampled arc from the drone into the view: every pixel is the pinhole image of a point
  // at least the near plane ahead, so none lies beyond fx / near + cx (the old defect's spikes).
  const gpa::geometry::CameraModel camera;
  std::vector<Vector3d> arc;
  for (int i = 0; i <= 40; ++i) {
    const double s = i / 40.0;
    arc.push_back({3.0 * s, 0.8 * s * s, 0.3 * std::sin(3.0 * s) - 0.02});
  }
  const double near = 0.3;
  const auto pieces =
      projectPolyline(camera, cameraFromWorld(camera, Vector3d::Zero(), 0.0), arc, near);
  ASSERT_EQ(pieces.size(), 1u);
  for (const Vector2d& px : pieces[0]) {
    EXPECT_LE(std::abs(px.x() - kCx), kFx * 0.8 / near + 1e-9);
    EXPECT_LE(std::abs(px.y() - kCy), kFx * 0.4 / near + 1e-9);
  }
}

}  // namespace
