// The CPU renderers against an independent ray caster: the depth of a world of floor, vertical
// cylinders and boxes equals, pixel for pixel, the exact ray-primitive intersections of
// tests/common/depth_raycast.hpp (written separately for the mapping tests); the noise model's
// statistics and determinism; the same image with one or two threads; and what a person needs
// to fly by the FPV image (sky above the horizon, the ground grid, lit and shaded faces).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/depth_raycast.hpp"
#include "common/poses.hpp"
#include "hardware/sim/renderer.hpp"

namespace gpa::sim {
namespace {

struct Worlds {
  World world{Aabb{Eigen::Vector3d(-20, -20, -1), Eigen::Vector3d(20, 20, 5)}};
  traj::AnalyticDistanceField truth;
};

// A floor, seeded cylinders and axis-aligned boxes, in both representations.
Worlds scene(unsigned seed) {
  Worlds w;
  w.world.addFloor();
  w.truth.boxes.push_back({Eigen::Vector3d(-20, -20, -0.5), Eigen::Vector3d(20, 20, 0)});
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(1.0, 9.0), uy(-4.0, 4.0), ur(0.1, 0.5), uh(0.5, 3.0);
  for (int i = 0; i < 10; ++i) {
    const double x = ux(rng), y = uy(rng), r = ur(rng), h = uh(rng);
    Primitive p;
    p.id = "c";  // (appended in steps: "c" + to_string(i) trips GCC 12's false -Wrestrict)
    p.id += std::to_string(i);
    p.shape = Cylinder{Eigen::Vector2d(x, y), r, 0.0, h};
    w.world.add(p);
    w.truth.cylinders.push_back({Eigen::Vector2d(x, y), r, 0.0, h});
  }
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d c(ux(rng), uy(rng), uh(rng) * 0.5), s(ur(rng) * 2, ur(rng) * 2, uh(rng));
    Primitive p;
    p.id = "b";
    p.id += std::to_string(i);
    p.shape = Box{c, s, 0.0};
    w.world.add(p);
    w.truth.boxes.push_back({c - 0.5 * s, c + 0.5 * s});
  }
  return w;
}

TEST(Renderer, DepthMatchesAnIndependentRayCaster) {
  const geometry::CameraModel cam;
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Worlds w = scene(seed);
    const geometry::Pose pose = test::poseAt({0.0, 0.3 * seed, 1.2}, 0.1 * seed);
    const geometry::DepthImage ours = renderDepth(w.world, cam, pose);
    const geometry::DepthImage truth = test::renderDepth(w.truth, cam, pose, 10.0);
    int agree = 0, hits = 0;
    double worst = 0.0;
    for (std::size_t i = 0; i < ours.depth.size(); ++i) {
      const double a = ours.depth[i], b = truth.depth[i];
      hits += b > 0.0f;
      const double err = std::abs(a - b);
      agree += err < 1e-4;
      worst = std::max(worst, err);
    }
    EXPECT_GT(hits, 100000);
    // exact intersections on both sides: only pixels whose ray grazes a silhouette may differ
    EXPECT_GE(agree, static_cast<int>(ours.depth.size()) - 20)
        << "worst difference " << worst << " m";
  }
}

TEST(Renderer, DepthRangeLimitsAndNoise) {
  World w(Aabb{Eigen::Vector3d(-20, -20, -1), Eigen::Vector3d(20, 20, 5)});
  Primitive wall;
  wall.id = "wall";
  wall.shape = Box{Eigen::Vector3d(3.1, 0, 0), Eigen::Vector3d(0.2, 30, 10),
                   0.0};  // front face at x = 3, fills the view
  w.add(wall);
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt({0, 0, 1});
  const geometry::DepthImage clean = renderDepth(w, cam, pose);
  for (float z : clean.depth)
    EXPECT_NEAR(z, 3.0, 1e-5);  // a fronto-parallel wall: depth 3 everywhere
  DepthNoise noise;
  noise.max_range = 2.5;
  for (float z : renderDepth(w, cam, pose, noise).depth) EXPECT_EQ(z, 0.0f);  // beyond the range
  noise = {};
  noise.sigma_1m = 0.005;
  noise.dropout = 0.1;
  const geometry::DepthImage a = renderDepth(w, cam, pose, noise, 7),
                             b = renderDepth(w, cam, pose, noise, 7);
  const geometry::DepthImage c = renderDepth(w, cam, pose, noise, 8);
  EXPECT_EQ(a.depth, b.depth) << "the same seed gives the same frame";
  EXPECT_NE(a.depth, c.depth);
  double sum = 0.0, sum2 = 0.0;
  int n = 0, dropped = 0;
  for (float z : a.depth) {
    if (z == 0.0f) {
      ++dropped;
      continue;
    }
    sum += z - 3.0;
    sum2 += (z - 3.0) * (z - 3.0);
    ++n;
  }
  const double sigma = 0.005 * 9.0;  // sigma_1m z^2
  EXPECT_NEAR(static_cast<double>(dropped) / a.depth.size(), 0.1, 0.005);
  EXPECT_NEAR(sum / n, 0.0, 4.0 * sigma / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(sum2 / n), sigma, 0.01 * sigma);
}

TEST(Renderer, ThreadsDoNotChangeTheImage) {
  const Worlds w = scene(4);
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt({0, 0, 1.0}, 0.2);
  DepthNoise noise;
  noise.sigma_1m = 0.005;
  EXPECT_EQ(renderDepth(w.world, cam, pose, noise, 3, {1}).depth,
            renderDepth(w.world, cam, pose, noise, 3, {2}).depth);
  EXPECT_EQ(renderFpv(w.world, cam, pose, {}, {1}).rgb, renderFpv(w.world, cam, pose, {}, {3}).rgb);
}

TEST(Renderer, TheFpvImageShowsSkyGroundGridAndShadedObstacles) {
  World w(Aabb{Eigen::Vector3d(-50, -50, -1), Eigen::Vector3d(50, 50, 10)});
  w.addFloor();
  Primitive red;
  red.id = "red";
  red.color = Eigen::Vector3f(0.8f, 0.1f, 0.1f);
  red.shape = Box{Eigen::Vector3d(4, 0, 1), Eigen::Vector3d(1, 1, 2), 0.3};
  w.add(red);
  geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt({0, 0, 1});
  const link::RgbImage img = renderFpv(w, cam, pose);
  ASSERT_EQ(img.width, 640);
  ASSERT_EQ(img.height, 480);
  ASSERT_EQ(img.rgb.size(), 640u * 480u * 3u);
  auto px = [&](int u, int v) {
    const std::uint8_t* p = img.rgb.data() + (static_cast<std::size_t>(v) * 640 + u) * 3;
    return Eigen::Vector3i(p[0], p[1], p[2]);
  };
  // sky at the top: blue over red
  EXPECT_GT(px(320, 5).z(), px(320, 5).x());
  // the red box at the centre (gamma-encoded: red well above green and blue)
  const Eigen::Vector3i box = px(320, 240);
  EXPECT_GT(box.x(), 1.5 * box.y());
  EXPECT_GT(box.x(), 1.5 * box.z());
  // lit and shaded faces: the sun shines from above, so the floor is brighter than the box's
  // side that faces away from it
  // the floor: a grid line where x = 2 is darker than the floor between lines
  const Eigen::Vector3d on_line(2.0, -1.5, 0.0), off_line(2.5, -1.5, 0.0);
  Eigen::Vector2d a, b;
  const Eigen::Isometry3d camera_from_world =
      (pose.worldFromBody() * cam.body_from_camera).inverse();
  ASSERT_TRUE(cam.project(camera_from_world * on_line, a));
  ASSERT_TRUE(cam.project(camera_from_world * off_line, b));
  const Eigen::Vector3i line =
      px(static_cast<int>(std::lround(a.x())), static_cast<int>(std::lround(a.y())));
  const Eigen::Vector3i floor =
      px(static_cast<int>(std::lround(b.x())), static_cast<int>(std::lround(b.y())));
  EXPECT_LT(line.sum(), floor.sum());
  // the box's face toward the camera looks away from the sun (normal -x, light +x +y +z):
  // ambient only, darker than the same colour lit
  World lit = w;
  Primitive turned = red;
  turned.id = "turned";
  turned.shape = Box{Eigen::Vector3d(-4, 0, 1), Eigen::Vector3d(1, 1, 2),
                     0.0};  // behind: face +x toward the sun
  lit.add(turned);
  const link::RgbImage back = renderFpv(lit, cam, test::poseAt({0, 0, 1}, M_PI));
  const std::uint8_t* q = back.rgb.data() + (static_cast<std::size_t>(240) * 640 + 320) * 3;
  EXPECT_GT(q[0], box.x()) << "the face toward the sun is brighter";
}

}  // namespace
}  // namespace gpa::sim

#include "hardware/sim/sim_sensors.hpp"
#include "hardware/sim/sim_vehicle.hpp"

namespace gpa::sim {
namespace {

TEST(SimCameras, RenderOnTheirScheduleAtTheVehiclesPose) {
  const Worlds w = scene(5);
  SimVehicle vehicle;
  vehicle.reset({0.0, 0.0, 1.2}, 0.3);
  const geometry::CameraModel cam;
  DepthNoise noise;
  noise.sigma_1m = 0.005;
  SimDepthCamera depth(w.world, vehicle, cam, noise, 42);
  SimFpvCamera fpv(w.world, vehicle, cam);
  int frames = 0;
  std::vector<geometry::DepthImage> images;
  for (int k = 0; k <= 100; ++k) {  // 1 s at 100 Hz
    const double t = k * 0.01;
    vehicle.advanceTo(t);
    if (auto f = depth.poll(t)) {
      ++frames;
      EXPECT_NEAR(f->t, t, 1e-12);
      EXPECT_LT((f->pose.position - vehicle.state().position).norm(), 1e-12);
      images.push_back(f->image);
    }
  }
  EXPECT_EQ(frames, 31);  // 0, 1/30, ..., 1 s
  // the noise differs between frames, the geometry does not
  ASSERT_GE(images.size(), 2u);
  EXPECT_NE(images[0].depth, images[1].depth);
  const geometry::DepthImage clean =
      renderDepth(w.world, cam, test::poseAt({0, 0, 1.2}, 0.3));  // the hover pose
  int close = 0;
  for (std::size_t i = 0; i < clean.depth.size(); ++i)
    close += std::abs(images[0].depth[i] - clean.depth[i]) < 0.2;
  EXPECT_GT(close, static_cast<int>(clean.depth.size() * 0.95));
  // a second camera with the same seed sees the same frames
  SimVehicle twin;
  twin.reset({0.0, 0.0, 1.2}, 0.3);
  SimDepthCamera again(w.world, twin, cam, noise, 42);
  EXPECT_EQ(again.poll(0.0)->image.depth, images[0].depth);
  // the FPV camera: frames at 30 Hz, the newest wins after a gap
  EXPECT_TRUE(fpv.poll(0.0).has_value());
  EXPECT_FALSE(fpv.poll(0.01).has_value());
  EXPECT_TRUE(fpv.poll(0.5).has_value());
  EXPECT_FALSE(fpv.poll(0.51).has_value());
}

}  // namespace
}  // namespace gpa::sim
