// gpa-plan on maps, as a user runs it: optimize mode on depth images it has never seen (seeded
// random worlds rendered here by exact ray casting), on a PCD prior map and on a .bt map; the
// result is checked against the true geometry (drone radius 0.2 m), the limits and the target.
// Bad map input gets an error naming the field and the file.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <stdexcept>

#include "common/depth_raycast.hpp"
#include "common/gpa_plan_runner.hpp"
#include "planner/map/global/global_map.hpp"
#include "server/files/map_files.hpp"

using Eigen::Vector3d;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

using gpa::test::PlanRun;

struct World {
  gpa::traj::AnalyticDistanceField truth;
  Vector3d start, target;
};

// A floor and 2-4 pillars between the start and a target 4.2 m ahead, all within the camera's
// reliable range; the target keeps 0.7 m from every pillar. Unknown space counts as free, so no
// pillar may hide behind another (their silhouettes seen from the start keep 3 degrees apart):
// what one frame cannot show, no planner on that frame can avoid. For the same reason every pillar
// lies inside the camera's field of view. The hidden back halves remain.
World randomWorld(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(1.2, 3.4), uy(-1.6, 1.6), ur(0.2, 0.35), ut(-0.5, 0.5);
  std::uniform_int_distribution<int> count(2, 4);
  World w;
  w.start = Vector3d(0.0, 0.0, 1.0);
  w.target = Vector3d(4.2, ut(rng), 1.0);
  w.truth.boxes.push_back({Vector3d(-5, -5, -1), Vector3d(10, 5, 0)});  // floor, top at z = 0
  const int n = count(rng);
  for (int attempt = 0; static_cast<int>(w.truth.cylinders.size()) < n; ++attempt) {
    if (attempt > 20000) {  // the field of view is full
      if (w.truth.cylinders.size() >= 2) break;
      throw std::runtime_error("randomWorld: cannot place two pillars");
    }
    const double x = ux(rng), y = uy(rng), r = ur(rng);  // in this order, on every compiler
    const gpa::traj::VerticalCylinder c{Eigen::Vector2d(x, y), r, 0.0, 3.0};
    if ((c.center - w.target.head<2>()).norm() < c.radius + 0.7) continue;
    if ((c.center - w.start.head<2>()).norm() < c.radius + 0.8) continue;
    auto silhouette = [&](const gpa::traj::VerticalCylinder& k) {  // azimuth interval, radians
      const Eigen::Vector2d d = k.center - w.start.head<2>();
      const double mid = std::atan2(d.y(), d.x()),
                   half = std::asin(k.radius / d.norm()) + 3.0 * M_PI / 180.0;
      return std::pair<double, double>(mid - half, mid + half);
    };
    const auto own = silhouette(c);  // inside the camera's horizontal field of view (+-39.6 deg)
    bool hidden = std::max(std::abs(own.first), std::abs(own.second)) > 36.0 * M_PI / 180.0;
    for (const auto& other : w.truth.cylinders) {
      const auto a = silhouette(c), b = silhouette(other);
      hidden = hidden || (a.first < b.second && b.first < a.second);
    }
    if (hidden) continue;
    w.truth.cylinders.push_back(c);
  }
  return w;
}

using gpa::test::TempDir;

json cameraJson(const gpa::geometry::PinholeIntrinsics& k) {
  gpa::geometry::CameraModel camera;
  camera.intrinsics = k;
  return gpa::test::cameraJson(camera);
}

json problemFor(const World& w, const json& map) {
  return {{"mode", "optimize"},
          {"start", {{"p", gpa::test::vec3(w.start)}}},
          {"target", gpa::test::vec3(w.target)},
          {"desired_speed", 2.0},
          {"map", map}};
}

PlanRun runProblem(const TempDir& dir, const json& problem) {
  const fs::path file = dir.path / "problem.json";
  std::ofstream(file) << problem.dump(1);
  return gpa::test::runCommand(GPA_PLAN_EXE, file.string());
}

// The result flies safely through the true world, within the limits, to the target.
void expectSafeAgainstTruth(const PlanRun& run, const World& w) {
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json r = json::parse(run.out);
  EXPECT_NE(r.at("status").get<std::string>(), "infeasible") << run.out.substr(0, 400);
  const gpa::traj::Trajectory t = gpa::test::trajectoryFrom(r);
  const double vmax = r["limits"]["v"].get<double>(), amax = r["limits"]["a"].get<double>();
  double clearance = 1e9, speed = 0.0, accel = 0.0;
  Vector3d worst = Vector3d::Zero();
  for (double s = 0.0; s <= t.duration(); s += 0.002) {
    const double d = w.truth.evaluate(t.position(s), 0.0).distance;
    if (d < clearance) {
      clearance = d;
      worst = t.position(s);
    }
    speed = std::max(speed, t.velocity(s).norm());
    accel = std::max(accel, t.acceleration(s).norm());
  }
  std::string world;
  for (const auto& c : w.truth.cylinders) {
    world += " (" + std::to_string(c.center.x()) + ", " + std::to_string(c.center.y()) + ", r " +
             std::to_string(c.radius) + ")";
  }
  EXPECT_GE(clearance, 0.2) << "the drone (radius 0.2 m) touches the true geometry at "
                            << worst.transpose() << "; pillars" << world;
  EXPECT_LE(speed, vmax * 1.05);
  EXPECT_LE(accel, amax * 1.05);
  EXPECT_LT((t.position(t.duration()) - w.target).norm(), 1e-6);
  EXPECT_GT(r["map"]["occupied_voxels"].get<double>(), 100);
  EXPECT_TRUE(r["map"]["covers_start_and_target"].get<bool>());
}

TEST(GpaPlanMap, OptimizeOnDepthImagesItHasNeverSeenIsSafeAgainstTheTruth) {
  const gpa::geometry::CameraModel camera;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const World w = randomWorld(seed);
    TempDir dir;
    gpa::geometry::Pose pose;
    pose.position = w.start;
    gpa::server::writeDepthPng((dir.path / "depth.png").string(),
                               gpa::test::renderDepth(w.truth, camera, pose));
    const json map = {{"depth_frames",
                       {{{"image", "depth.png"},  // relative to the problem file
                         {"camera", cameraJson(camera.intrinsics)},
                         {"pose", {{"p", gpa::test::vec3(w.start)}, {"q", {1, 0, 0, 0}}}}}}}};
    expectSafeAgainstTruth(runProblem(dir, problemFor(w, map)), w);
  }
}

TEST(GpaPlanMap, SeveralFramesWithAnOffsetCameraAndExplicitExtrinsics) {
  const World w = randomWorld(11);
  TempDir dir;
  gpa::geometry::CameraModel camera;
  camera.body_from_camera.translation() = Vector3d(0.1, 0.0, 0.05);
  json T = json::array();
  for (int r = 0; r < 4; ++r) {
    T.push_back({camera.body_from_camera.matrix()(r, 0), camera.body_from_camera.matrix()(r, 1),
                 camera.body_from_camera.matrix()(r, 2), camera.body_from_camera.matrix()(r, 3)});
  }
  json frames = json::array();
  for (int i = 0; i < 3; ++i) {
    gpa::geometry::Pose pose;
    pose.position = w.start + Vector3d(0.0, 0.3 * (i - 1), 0.0);
    pose.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(0.25 * (i - 1), Eigen::Vector3d::UnitZ()));
    // (built in steps: "d" + to_string(i) + ".png" trips GCC 12's false -Wrestrict)
    std::string name = "d";
    name += std::to_string(i);
    name += ".png";
    gpa::server::writeDepthPng((dir.path / name).string(),
                               gpa::test::renderDepth(w.truth, camera, pose));
    json cam = cameraJson(camera.intrinsics);
    cam["T_body_camera"] = T;
    const Eigen::Quaterniond& q = pose.orientation;
    frames.push_back(
        {{"image", (dir.path / name).string()},  // absolute this time
         {"camera", cam},
         {"pose", {{"p", gpa::test::vec3(pose.position)}, {"q", {q.w(), q.x(), q.y(), q.z()}}}}});
  }
  const PlanRun run = runProblem(dir, problemFor(w, {{"depth_frames", frames}}));
  expectSafeAgainstTruth(run, w);
  EXPECT_EQ(json::parse(run.out)["map"]["depth_frames"].get<int>(), 3);
}

// Points on the true surfaces, 2 cm apart: what a prior survey would give.
std::vector<Eigen::Vector3f> surfacePoints(const World& w) {
  std::vector<Eigen::Vector3f> pts;
  for (const auto& c : w.truth.cylinders) {
    for (double z = 0.0; z <= 3.0; z += 0.02) {
      for (double a = 0.0; a < 2 * M_PI; a += 0.02 / c.radius) {
        pts.emplace_back(static_cast<float>(c.center.x() + c.radius * std::cos(a)),
                         static_cast<float>(c.center.y() + c.radius * std::sin(a)),
                         static_cast<float>(z));
      }
    }
  }
  for (double x = -1.0; x <= 6.0; x += 0.05)
    for (double y = -3.0; y <= 3.0; y += 0.05)
      pts.emplace_back(static_cast<float>(x), static_cast<float>(y), 0.0f);
  return pts;
}

TEST(GpaPlanMap, PlansOnAPcdPriorMap) {
  const World w = randomWorld(21);
  TempDir dir;
  gpa::server::writePointCloudPcd((dir.path / "prior.pcd").string(), surfacePoints(w));
  const PlanRun run = runProblem(dir, problemFor(w, {{"file", "prior.pcd"}}));
  expectSafeAgainstTruth(run, w);
  EXPECT_GT(json::parse(run.out)["map"]["prior_points"].get<double>(), 1000);
}

TEST(GpaPlanMap, PlansOnAnOctomapBtFile) {
  const World w = randomWorld(22);
  TempDir dir;
  gpa::map::GlobalMap global;
  global.insertOccupied(surfacePoints(w));
  gpa::server::writeOctreeBt((dir.path / "map.bt").string(), global);
  expectSafeAgainstTruth(runProblem(dir, problemFor(w, {{"file", "map.bt"}})), w);
}

TEST(GpaPlanMap, BadMapInputNamesTheFieldAndTheFile) {
  const World w = randomWorld(31);
  TempDir dir;
  const gpa::geometry::CameraModel camera;
  gpa::geometry::Pose pose;
  pose.position = w.start;
  gpa::server::writeDepthPng((dir.path / "depth.png").string(),
                             gpa::test::renderDepth(w.truth, camera, pose));
  auto frame = [&](const std::string& image, json cam, json q) {
    return json{{"depth_frames",
                 {{{"image", image},
                   {"camera", cam},
                   {"pose", {{"p", gpa::test::vec3(w.start)}, {"q", q}}}}}}};
  };
  const json good_cam = cameraJson(camera.intrinsics);
  json small_cam = good_cam;
  small_cam["width"] = 320;
  small_cam["height"] = 240;
  json bad_T = good_cam;
  bad_T["T_body_camera"] = {{2, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
  const std::vector<std::pair<json, std::string>> cases = {
      {frame("missing.png", good_cam, {1, 0, 0, 0}),
       "map.depth_frames[0].image: " + (dir.path / "missing.png").string() + ": cannot read"},
      {frame("depth.png", small_cam, {1, 0, 0, 0}), "is 640 x 480, the camera is 320 x 240"},
      {frame("depth.png", good_cam, {1, 1, 0, 0}),
       "map.depth_frames[0].pose.q: not a unit quaternion"},
      {frame("depth.png", bad_T, {1, 0, 0, 0}),
       "map.depth_frames[0].camera.T_body_camera: not a rigid transform"},
      {frame("depth.png", json{{"width", 640}}, {1, 0, 0, 0}),
       "map.depth_frames[0].camera.height: missing required field"},
      {{{"file", "map.obj"}},
       "map.file: '" + (dir.path / "map.obj").string() + "': expected a .pcd or .bt file"},
      {{{"file", "none.pcd"}}, "map.file: " + (dir.path / "none.pcd").string() + ": cannot read"},
      {{{"file", "none.bt"}}, "none.bt: cannot read"},
      {{{"grid", {{"resolution", 0.1}}}}, "map: expected depth_frames, file, or both"},
      {{{"file", "x.pcd"}, {"grid", {{"resolution", -1}}}},
       "map.grid.resolution: must be positive, got -1"},
      {{{"file", "x.pcd"}, {"colour", 1}},
       "map.colour: unknown field (depth_frames, file, grid, center)"},
  };
  for (const auto& [map, expected] : cases) {
    const PlanRun run = runProblem(dir, problemFor(w, map));
    EXPECT_EQ(run.exit_code, 2) << map.dump();
    EXPECT_NE(run.err.find(expected), std::string::npos) << map.dump() << "\n -> " << run.err;
    EXPECT_TRUE(run.out.empty());
  }
  json both = problemFor(w, frame("depth.png", good_cam, {1, 0, 0, 0}));
  both["obstacles"] = json::array();
  const PlanRun run = runProblem(dir, both);
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("map: give either obstacles or map, not both"), std::string::npos)
      << run.err;
}

}  // namespace
