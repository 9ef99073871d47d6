// Gaze registration g_I -> g_D against exact ray casting of known geometry: the identity for
// identical cameras, the analytic wall intersection seen through an offset, rotated FPV camera,
// the nearer pillar in front of a wall, and the maximum perception range where the ray meets
// nothing.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "common/depth_raycast.hpp"
#include "common/poses.hpp"
#include "planner/intent/gaze_registration.hpp"

namespace gpa::intent {
namespace {

using test::poseAt;

traj::AnalyticDistanceField wallAndPillar() {
  traj::AnalyticDistanceField w;
  w.boxes.push_back({Eigen::Vector3d(3.5, -10, -5), Eigen::Vector3d(4.0, 10, 6)});
  w.cylinders.push_back({Eigen::Vector2d(2.0, 0.3), 0.3, -5.0, 6.0});
  return w;
}

double axisDistance2d(const Eigen::Vector3d& p, const Eigen::Vector3d& axis) {
  return (p - axis).head<2>().norm();
}

// An FPV camera 6 cm left and 4 cm above the depth camera, pitched down 3 degrees, wider lens.
geometry::CameraModel offsetFpv() {
  geometry::CameraModel fpv;
  fpv.intrinsics = {640, 480, 320.0, 320.0, 318.0, 242.0};
  fpv.body_from_camera.translation() = Eigen::Vector3d(0.02, 0.06, 0.04);
  fpv.body_from_camera.linear() =
      Eigen::AngleAxisd(-3.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      geometry::defaultBodyFromCamera().linear();
  return fpv;
}

TEST(GazeRegistration, IsTheIdentityForIdenticalCameras) {
  const geometry::CameraModel cam;
  const geometry::Pose pose = poseAt({0, 0, 1}, 0.2);
  const geometry::DepthImage depth = test::renderDepth(wallAndPillar(), cam, pose);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(5, 635), v(5, 475);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d g(u(rng), v(rng));
    const GazeRegistration r = registerGaze(g, cam, cam, pose, depth);
    EXPECT_TRUE(r.in_depth_image);
    EXPECT_LT((r.depth_pixel - g).norm(), 1e-6);
  }
}

TEST(GazeRegistration, MeetsTheTrueSurfaceThroughAnOffsetFpvCamera) {
  const geometry::CameraModel depth_cam, fpv = offsetFpv();
  const geometry::Pose pose = poseAt({0.3, -0.2, 1.2}, -0.1);
  const auto world = wallAndPillar();
  const geometry::DepthImage depth = test::renderDepth(world, depth_cam, pose);
  const Eigen::Isometry3d depth_from_world =
      (pose.worldFromBody() * depth_cam.body_from_camera).inverse();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(40, 600), v(40, 440);
  int hits = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d g(u(rng), v(rng));
    const Ray3 ray = gazeRay(g, fpv, pose);
    const double truth = test::firstHit(world, ray.origin, ray.direction);
    const GazeRegistration r = registerGaze(g, fpv, depth_cam, pose, depth);
    if (!std::isfinite(truth) || truth > 4.5) continue;
    // the true point must be visible to the depth camera too (not hidden behind the pillar)
    const Eigen::Vector3d p = ray.origin + truth * ray.direction;
    Eigen::Vector2d px;
    ASSERT_TRUE(depth_cam.project(depth_from_world * p, px));
    if (!depth_cam.inImage(px)) continue;
    // ... and away from a depth edge (within 3 px, where the nearest pixel may show the other side)
    bool clean = true;
    for (int dv = -3; dv <= 3; ++dv)
      for (int du = -3; du <= 3; ++du) {
        const int uu = std::clamp(static_cast<int>(std::lround(px.x())) + du, 0, 639);
        const int vv = std::clamp(static_cast<int>(std::lround(px.y())) + dv, 0, 479);
        clean = clean && std::abs(depth.at(uu, vv) - (depth_from_world * p).z()) < 0.1;
      }
    if (!clean) continue;
    ++hits;
    EXPECT_TRUE(r.hit_surface);
    EXPECT_NEAR(r.range, truth, 0.03) << "pixel " << g.transpose();
    EXPECT_LT((r.depth_pixel - px).norm(), 3.0);
  }
  EXPECT_GT(hits, 150);
}

TEST(GazeRegistration, AtDepthEdgesTheRayNeverPassesThroughWhatItMeets) {
  // Gaze pixels crowded around the pillar's silhouette, seen through an FPV camera 12 cm beside
  // the depth camera (parallax moves the ray's projection across the depth edge): wherever the
  // FPV ray truly meets the pillar, and the depth camera sees that point, the registration stops
  // there (within 3 cm), never behind it on the wall or at the perception range.
  geometry::CameraModel fpv = offsetFpv();
  fpv.body_from_camera.translation() = Eigen::Vector3d(0.02, 0.12, 0.0);
  const geometry::CameraModel depth_cam;
  const geometry::Pose pose = poseAt({0.0, 0.0, 1.0}, 0.0);
  const auto world = wallAndPillar();
  const geometry::DepthImage depth = test::renderDepth(world, depth_cam, pose);
  const Eigen::Isometry3d depth_from_world =
      (pose.worldFromBody() * depth_cam.body_from_camera).inverse();
  // the pillar's silhouette columns in the FPV image at eye height
  const Eigen::Vector3d axis(2.0, 0.3, 1.0);
  int checked = 0;
  for (double side : {-1.0, 1.0}) {
    const Eigen::Vector3d eye = (pose.worldFromBody() * fpv.body_from_camera).translation();
    const Eigen::Vector2d d = (axis - eye).head<2>();
    const double edge_angle = std::atan2(d.y(), d.x()) + side * std::asin(0.3 / d.norm());
    const Eigen::Vector3d edge_point =
        eye + Eigen::Vector3d(std::cos(edge_angle), std::sin(edge_angle), 0.0);
    Eigen::Vector2d edge_px;
    ASSERT_TRUE(
        fpv.project((pose.worldFromBody() * fpv.body_from_camera).inverse() * edge_point, edge_px));
    for (double du = -4.0; du <= 4.0; du += 0.25) {
      for (double v = 200.0; v <= 280.0; v += 20.0) {
        const Eigen::Vector2d g(edge_px.x() + du, v);
        const Ray3 ray = gazeRay(g, fpv, pose);
        const double truth = test::firstHit(world, ray.origin, ray.direction);
        const Eigen::Vector3d p = ray.origin + truth * ray.direction;
        if (!(truth < 4.5) || axisDistance2d(p, axis) > 0.31)
          continue;  // meets the wall, not the pillar
        Eigen::Vector2d px;
        if (!depth_cam.project(depth_from_world * p, px) || !depth_cam.inImage(px)) continue;
        const float seen =
            depth.at(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
        if (std::abs(seen - (depth_from_world * p).z()) > 0.05)
          continue;  // the depth camera sees something else there
        ++checked;
        const GazeRegistration r = registerGaze(g, fpv, depth_cam, pose, depth);
        EXPECT_TRUE(r.hit_surface) << "gaze pixel " << g.transpose();
        EXPECT_LT(r.range, truth + 0.03)
            << "gaze pixel " << g.transpose() << " passes through the pillar";
      }
    }
  }
  EXPECT_GT(checked, 40);
}

TEST(GazeRegistration, StopsAtTheMaximumRangeWhereTheRayMeetsNothing) {
  const geometry::CameraModel depth_cam, fpv = offsetFpv();
  const geometry::Pose pose = poseAt({0, 0, 1}, 0.0);
  traj::AnalyticDistanceField far;
  far.boxes.push_back(
      {Eigen::Vector3d(8.0, -20, -5), Eigen::Vector3d(9.0, 20, 6)});  // beyond 4.5 m
  const geometry::DepthImage depth = test::renderDepth(far, depth_cam, pose);
  const GazeRegistration r = registerGaze({320, 240}, fpv, depth_cam, pose, depth);
  EXPECT_FALSE(r.hit_surface);
  EXPECT_DOUBLE_EQ(r.range, 4.5);
  const Ray3 ray = gazeRay({320, 240}, fpv, pose);
  EXPECT_LT((r.point_world - (ray.origin + 4.5 * ray.direction)).norm(), 1e-9);
  EXPECT_TRUE(r.in_depth_image);
}

}  // namespace
}  // namespace gpa::intent
