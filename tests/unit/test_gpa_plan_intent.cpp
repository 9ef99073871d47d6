// gpa-plan's intent and replan modes as a user runs them, on depth images and gaze traces they have
// never seen: seeded random pillars and rings rendered here by exact ray casting, written as PNG,
// and 120 Hz gaze traces with noise, a blink and a glance. Every expectation comes from the
// scene's geometry: which side of which pillar the gaze passes, where the gaze ray meets the
// perception range (measured in the FPV camera's own frame), where the pillar's surface is.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/depth_raycast.hpp"
#include "common/gpa_plan_runner.hpp"
#include "common/intent_scenes.hpp"
#include "server/files/map_files.hpp"

using Eigen::Vector2d;
using Eigen::Vector3d;
using nlohmann::json;

namespace {

using gpa::geometry::CameraModel;
using gpa::geometry::Pose;
using gpa::test::TempDir;

struct Pillars {
  gpa::traj::AnalyticDistanceField world;
  gpa::traj::VerticalCylinder left, right;  // left: larger body y
  double x = 0.0;                           // the pillars' common depth
  Vector3d gap_point;                       // mid-gap, at the camera's height
};

// Two pillars side by side at a random depth, with a gap of 0.7 to 1.2 m between their surfaces.
Pillars randomPillars(std::mt19937& rng, double eye_height) {
  std::uniform_real_distribution<double> ux(2.0, 3.2), uc(-0.5, 0.5), ur(0.15, 0.35), ug(0.7, 1.2);
  Pillars p;
  p.x = ux(rng);
  const double center = uc(rng), gap = ug(rng), rl = ur(rng), rr = ur(rng);
  p.left = {Vector2d(p.x, center + 0.5 * gap + rl), rl, 0.0, 3.0};
  p.right = {Vector2d(p.x, center - 0.5 * gap - rr), rr, 0.0, 3.0};
  gpa::test::addFloor(p.world);
  p.world.cylinders = {p.left, p.right};
  p.gap_point = Vector3d(p.x, center, eye_height);
  return p;
}

// An FPV camera offset from the depth camera (3 cm left, 5 cm up, pitched 4 degrees down, wider
// lens), as on a drone with separate FPV and depth cameras.
CameraModel offsetFpv() {
  CameraModel fpv;
  fpv.intrinsics = {800, 600, 420.0, 420.0, 399.5, 299.5};
  fpv.body_from_camera.translation() = Vector3d(0.05, 0.03, 0.05);
  fpv.body_from_camera.linear() =
      Eigen::AngleAxisd(4.0 * M_PI / 180.0, Vector3d::UnitY()).toRotationMatrix() *
      gpa::geometry::defaultBodyFromCamera().linear();
  return fpv;
}

// 20 samples at 120 Hz fixating `pixel` with 3 px noise; among the last ten, a blink (two samples:
// one lost pupil with null u, v and one at confidence 0.1) and a glance (two samples 150 px away).
json gazeTrace(std::mt19937& rng, const Vector2d& pixel) {
  std::normal_distribution<double> noise(0.0, 3.0);
  json trace = json::array();
  for (int i = 0; i < 20; ++i) {
    const double t = 10.0 + i / 120.0;
    if (i == 12) {
      trace.push_back({{"t", t}, {"u", nullptr}, {"v", nullptr}, {"confidence", 0.0}});
    } else if (i == 13) {
      trace.push_back(
          {{"t", t}, {"u", pixel.x() + 40.0}, {"v", pixel.y() - 90.0}, {"confidence", 0.1}});
    } else if (i == 16 || i == 17) {
      trace.push_back(
          {{"t", t}, {"u", pixel.x() + 150.0}, {"v", pixel.y() + 20.0}, {"confidence", 0.95}});
    } else {
      trace.push_back({{"t", t},
                       {"u", pixel.x() + noise(rng)},
                       {"v", pixel.y() + noise(rng)},
                       {"confidence", 0.95}});
    }
  }
  return trace;
}

struct Scene {
  TempDir dir;
  CameraModel depth_camera, fpv;
  Pose pose;
};

// Writes the depth image of `world` and returns the intent problem for a fixation on `look_at`.
json intentProblem(Scene& s, const gpa::traj::AnalyticDistanceField& world, const Vector3d& look_at,
                   std::mt19937& rng) {
  gpa::server::writeDepthPng((s.dir.path / "depth.png").string(),
                             gpa::test::renderDepth(world, s.depth_camera, s.pose));
  json problem = {
      {"mode", "intent"},
      {"depth", {{"image", "depth.png"}, {"camera", gpa::test::cameraJson(s.depth_camera)}}},
      {"pose", gpa::test::poseJson(s.pose)},
      {"gaze", gazeTrace(rng, gpa::test::pixelOf(look_at, s.fpv, s.pose))}};
  if (s.fpv.intrinsics.width != s.depth_camera.intrinsics.width ||
      !s.fpv.body_from_camera.isApprox(s.depth_camera.body_from_camera)) {
    problem["fpv"] = {{"camera", gpa::test::cameraJson(s.fpv)}};
  }
  return problem;
}

json run(const Scene& s, const json& problem, int expect_exit = 0) {
  const auto file = s.dir.path / "problem.json";
  std::ofstream(file) << problem.dump(1);
  const gpa::test::PlanRun r = gpa::test::runCommand(GPA_PLAN_EXE, file.string());
  EXPECT_EQ(r.exit_code, expect_exit) << r.err;
  if (r.exit_code != 0) return json{{"error", r.err}};
  return json::parse(r.out);
}

Vector3d vec(const json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

// The local target lies on the filtered gaze ray at the perception range: 4.5 m from the FPV
// camera's centre, and seen by the FPV camera exactly at the filtered pixel.
void expectTargetOnFilteredGazeRay(const Scene& s, const json& r, double range = 4.5) {
  const Vector3d target = vec(r.at("local_target"));
  const Eigen::Isometry3d world_from_fpv = s.pose.worldFromBody() * s.fpv.body_from_camera;
  EXPECT_NEAR((target - world_from_fpv.translation()).norm(), range, 1e-6);
  const Vector2d filtered(r["gaze_filtered"]["u"].get<double>(),
                          r["gaze_filtered"]["v"].get<double>());
  EXPECT_LT((gpa::test::pixelOf(target, s.fpv, s.pose) - filtered).norm(), 1e-6);
}

// The filter ignored the blink and the glance: it sits on the fixation, within the noise.
void expectFilterIgnoredBlinkAndGlance(const Scene& s, const json& r, const Vector3d& look_at) {
  const json& g = r.at("gaze_filtered");
  EXPECT_EQ(g["state"], "fixating");
  const Vector2d truth = gpa::test::pixelOf(look_at, s.fpv, s.pose);
  EXPECT_LT((Vector2d(g["u"].get<double>(), g["v"].get<double>()) - truth).norm(), 4.0);
  EXPECT_EQ(r["gaze_samples"]["blinks_rejected"].get<int>(), 2);
}

int countRole(const json& r, const std::string& role) {
  int n = 0;
  for (const json& c : r.at("clusters")) n += c["role"] == role;
  return n;
}

double axisDistance(const Vector3d& p, const gpa::traj::VerticalCylinder& c) {
  return (p.head<2>() - c.center).norm();
}

void setUpScene(Scene& s, std::mt19937& rng, unsigned seed) {
  std::uniform_real_distribution<double> uh(0.8, 1.4), uyaw(-0.15, 0.15);
  s.pose = gpa::test::poseAt(Vector3d(0.0, 0.0, uh(rng)), uyaw(rng));
  s.fpv = seed % 2 == 0 ? offsetFpv() : s.depth_camera;
}

TEST(GpaPlanIntent, GazeThroughTheGapMarksBothMarginsAndPutsTheWaypointInTheGap) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Scene s;
    setUpScene(s, rng, seed);
    const Pillars p = randomPillars(rng, s.pose.position.z());
    const json r = run(s, intentProblem(s, p.world, p.gap_point, rng));
    ASSERT_TRUE(r.value("valid", false)) << r.dump();
    expectFilterIgnoredBlinkAndGlance(s, r, p.gap_point);
    EXPECT_TRUE(r["found_margin2"].get<bool>());
    EXPECT_EQ(countRole(r, "margin1"), 1);
    EXPECT_EQ(countRole(r, "margin2"), 1);
    EXPECT_EQ(countRole(r, "hit"), 0);
    // one margin on each pillar
    int on_left = 0, on_right = 0;
    for (const json& c : r["clusters"]) {
      const Vector3d center = vec(c["center"]);
      on_left += axisDistance(center, p.left) < p.left.radius;
      on_right += axisDistance(center, p.right) < p.right.radius;
    }
    EXPECT_EQ(on_left, 1);
    EXPECT_EQ(on_right, 1);
    // the waypoint lies in the gap: between the pillars, clear of both
    ASSERT_EQ(r["waypoints"].size(), 1u);
    const Vector3d w = vec(r["waypoints"][0]);
    EXPECT_LT(w.y(), p.left.center.y() - p.left.radius - 0.1);
    EXPECT_GT(w.y(), p.right.center.y() + p.right.radius + 0.1);
    EXPECT_NEAR(w.x(), p.x, 0.35);
    expectTargetOnFilteredGazeRay(s, r);
    EXPECT_FALSE(r["target_moved"].get<bool>());
    ASSERT_EQ(r["path"].size(), 3u);  // start, the waypoint, the local target
    EXPECT_LT((vec(r["path"][0]) - s.pose.position).norm(), 1e-9);
  }
}

TEST(GpaPlanIntent, GazeBesideBothPutsTheWaypointOnThatSide) {
  for (unsigned seed = 11; seed <= 16; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Scene s;
    setUpScene(s, rng, seed);
    const Pillars p = randomPillars(rng, s.pose.position.z());
    // beside the left (+1) or the right (-1) pillar, whichever keeps the gaze in the FPV image
    auto lookBeside = [&](double side) {
      const auto& c = side > 0 ? p.left : p.right;
      return Vector3d(p.x, c.center.y() + side * (c.radius + 0.6), s.pose.position.z());
    };
    const double side =
        std::abs(gpa::test::pixelOf(lookBeside(1.0), s.fpv, s.pose).x() - s.fpv.intrinsics.cx) <
                std::abs(gpa::test::pixelOf(lookBeside(-1.0), s.fpv, s.pose).x() -
                         s.fpv.intrinsics.cx)
            ? 1.0
            : -1.0;
    const auto& near = side > 0 ? p.left : p.right;
    const Vector3d look = lookBeside(side);
    ASSERT_TRUE(s.fpv.inImage(gpa::test::pixelOf(look, s.fpv, s.pose)));
    const json r = run(s, intentProblem(s, p.world, look, rng));
    ASSERT_TRUE(r.value("valid", false)) << r.dump();
    expectFilterIgnoredBlinkAndGlance(s, r, look);
    EXPECT_FALSE(r["found_margin2"].get<bool>());
    ASSERT_EQ(countRole(r, "margin1"), 1);
    for (const json& c : r["clusters"]) {
      if (c["role"] == "margin1") {
        EXPECT_LT(axisDistance(vec(c["center"]), near), near.radius);
      }
    }
    ASSERT_EQ(r["waypoints"].size(), 1u);
    const Vector3d w = vec(r["waypoints"][0]);
    // on the gaze's side of the near pillar, clear of its surface (the waypoint sits at the
    // cluster's depth on the gaze ray, which converges toward the drone)
    EXPECT_GT(side * (w.y() - near.center.y()), near.radius + 0.1)
        << "the waypoint is on the gaze's side";
    EXPECT_GT(axisDistance(w, near), near.radius + 0.1);
    expectTargetOnFilteredGazeRay(s, r);
  }
}

TEST(GpaPlanIntent, GazeOnAPillarMarksAHitClusterAndStopsShortOfIt) {
  for (unsigned seed = 21; seed <= 26; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Scene s;
    setUpScene(s, rng, seed);
    const Pillars p = randomPillars(rng, s.pose.position.z());
    const auto& target_pillar = seed % 2 ? p.left : p.right;
    // the point of the pillar's surface facing the FPV camera, at eye height
    const Vector3d eye = (s.pose.worldFromBody() * s.fpv.body_from_camera).translation();
    const Vector2d toward = (eye.head<2>() - target_pillar.center).normalized();
    const Vector3d look(target_pillar.center.x() + target_pillar.radius * toward.x(),
                        target_pillar.center.y() + target_pillar.radius * toward.y(), eye.z());
    const json r = run(s, intentProblem(s, p.world, look, rng));
    ASSERT_TRUE(r.value("valid", false)) << r.dump();
    expectFilterIgnoredBlinkAndGlance(s, r, look);
    ASSERT_FALSE(r["clusters"].empty());
    EXPECT_EQ(r["clusters"][0]["role"], "hit") << "the cluster under the gaze comes first";
    EXPECT_LT(axisDistance(vec(r["clusters"][0]["center"]), target_pillar), target_pillar.radius);
    EXPECT_EQ(countRole(r, "hit"), 1);
    EXPECT_TRUE(r["hit_surface"].get<bool>());
    // the target stands 0.8 m in front of the surface, on the filtered gaze ray (the filtered
    // gaze wanders within the noise, so the surface range is taken at the filtered pixel)
    EXPECT_TRUE(r["target_moved"].get<bool>());
    const Eigen::Isometry3d world_from_fpv = s.pose.worldFromBody() * s.fpv.body_from_camera;
    const Vector3d ray_dir = (vec(r["local_target"]) - world_from_fpv.translation()).normalized();
    const double surface = gpa::test::firstHit(p.world, world_from_fpv.translation(), ray_dir);
    EXPECT_NEAR(r["target_range"].get<double>(), surface - 0.8, 0.02);
    expectTargetOnFilteredGazeRay(s, r, r["target_range"].get<double>());
    EXPECT_GT(axisDistance(vec(r["local_target"]), target_pillar), target_pillar.radius + 0.5);
  }
}

TEST(GpaPlanIntent, GazeThroughARingMarksItAsHitAndPutsTheWaypointInTheHole) {
  for (unsigned seed = 31; seed <= 36; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Scene s;
    setUpScene(s, rng, seed);
    std::uniform_real_distribution<double> ux(2.2, 3.4), uy(-0.4, 0.4), uz(-0.2, 0.2), uh(0.8, 1.2);
    const Vector3d center(ux(rng), uy(rng), s.pose.position.z() + uz(rng));
    const double hole = uh(rng), bar = 0.12;
    gpa::traj::AnalyticDistanceField world;
    gpa::test::addFloor(world);
    const double h = 0.5 * hole, x0 = center.x() - 0.05, x1 = center.x() + 0.05, y = center.y(),
                 z = center.z();
    world.boxes.push_back(
        {Vector3d(x0, y - h - bar, z + h), Vector3d(x1, y + h + bar, z + h + bar)});
    world.boxes.push_back(
        {Vector3d(x0, y - h - bar, z - h - bar), Vector3d(x1, y + h + bar, z - h)});
    world.boxes.push_back({Vector3d(x0, y + h, z - h), Vector3d(x1, y + h + bar, z + h)});
    world.boxes.push_back({Vector3d(x0, y - h - bar, z - h), Vector3d(x1, y - h, z + h)});
    const json r = run(s, intentProblem(s, world, center, rng));
    ASSERT_TRUE(r.value("valid", false)) << r.dump();
    expectFilterIgnoredBlinkAndGlance(s, r, center);
    ASSERT_EQ(countRole(r, "hit"), 1);
    EXPECT_LT((vec(r["clusters"][0]["center"]) - center).norm(), 0.1);
    ASSERT_EQ(r["waypoints"].size(), 1u);
    EXPECT_LT((vec(r["waypoints"][0]) - center).norm(), 0.15) << "the waypoint lies in the hole";
    expectTargetOnFilteredGazeRay(s, r);
  }
}

TEST(GpaPlanIntent, ABlinkOrAGlanceAtTheEndDoesNotMoveTheIntent) {
  std::mt19937 rng(41);
  Scene s;
  s.pose = gpa::test::poseAt(gpa::test::kDronePosition);
  s.fpv = s.depth_camera;
  json problem = intentProblem(s, gpa::test::twoPillars(), {3.0, 0.0, 1.0}, rng);
  const json steady = run(s, problem);
  for (const char* ending : {"blink", "glance"}) {
    SCOPED_TRACE(ending);
    json p = problem;
    const double t = p["gaze"].back()["t"].get<double>();
    for (int i = 1; i <= 2; ++i) {
      if (std::string(ending) == "blink") {
        p["gaze"].push_back({{"t", t + i / 120.0}, {"u", 5.0}, {"v", 5.0}, {"confidence", 0.05}});
      } else {
        p["gaze"].push_back(
            {{"t", t + i / 120.0}, {"u", 600.0}, {"v", 100.0}, {"confidence", 0.95}});
      }
    }
    const json r = run(s, p);
    EXPECT_EQ(r["gaze_filtered"]["state"], "fixating");
    EXPECT_LT((vec(r["local_target"]) - vec(steady["local_target"])).norm(), 0.05);
    EXPECT_EQ(r["waypoints"].size(), steady["waypoints"].size());
  }
  // ... while a real shift of fixation is followed
  json p = problem;
  const double t = p["gaze"].back()["t"].get<double>();
  const Vector2d beside = gpa::test::pixelOf({3.0, 1.5, 1.0}, s.fpv, s.pose);
  for (int i = 1; i <= 8; ++i)
    p["gaze"].push_back({{"t", t + i / 120.0}, {"u", beside.x()}, {"v", beside.y()}});
  const json shifted = run(s, p);
  EXPECT_LT((Vector2d(shifted["gaze_filtered"]["u"].get<double>(),
                      shifted["gaze_filtered"]["v"].get<double>()) -
             beside)
                .norm(),
            1e-6);
  EXPECT_GT(vec(shifted["local_target"]).y(), 1.5);
}

TEST(GpaPlanIntent, LostGazeHasNoIntentAndSaysWhy) {
  std::mt19937 rng(51);
  Scene s;
  s.pose = gpa::test::poseAt(gpa::test::kDronePosition);
  s.fpv = s.depth_camera;
  json problem = intentProblem(s, gpa::test::twoPillars(), {3.0, 0.0, 1.0}, rng);
  problem["time"] =
      problem["gaze"].back()["t"].get<double>() + 1.0;  // a second after the last sample
  const json r = run(s, problem);
  EXPECT_FALSE(r["valid"].get<bool>());
  EXPECT_EQ(r["reason"], "gaze lost");
  EXPECT_TRUE(r["local_target"].is_null());
  EXPECT_TRUE(r["path"].empty());
}

TEST(GpaPlanIntent, TheRcBaselineFliesAlongTheSticks) {
  Scene s;
  s.pose = gpa::test::poseAt(gpa::test::kDronePosition, 0.3);
  gpa::server::writeDepthPng(
      (s.dir.path / "depth.png").string(),
      gpa::test::renderDepth(gpa::test::emptyScene(), s.depth_camera, s.pose));
  const json problem = {
      {"mode", "intent"},
      {"depth", {{"image", "depth.png"}, {"camera", gpa::test::cameraJson(s.depth_camera)}}},
      {"pose", gpa::test::poseJson(s.pose)},
      {"rc", {{"pitch", 0.6}, {"roll", 0.6}}}};
  const json r = run(s, problem);
  EXPECT_EQ(r["source"], "rc");
  // forward-right at 45 degrees from the heading 0.3 rad, 4.5 m away, straight there
  const Vector3d expected =
      s.pose.position + 4.5 * Vector3d(std::cos(0.3 - M_PI / 4), std::sin(0.3 - M_PI / 4), 0.0);
  EXPECT_LT((vec(r["local_target"]) - expected).norm(), 1e-9);
  EXPECT_EQ(r["path"].size(), 2u);
  EXPECT_TRUE(r["clusters"].empty());
}

// The replan: the intent, then the optimiser on the map of the same depth image, at the
// throttle's speed; checked against the true pillars.
TEST(GpaPlanReplan, FliesThroughTheGapTheGazeChose) {
  for (unsigned seed = 61; seed <= 64; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    Scene s;
    setUpScene(s, rng, seed);
    const Pillars p = randomPillars(rng, s.pose.position.z());
    json problem = intentProblem(s, p.world, p.gap_point, rng);
    problem["mode"] = "replan";
    problem["throttle"] = 0.7;
    problem["velocity"] = {0.5, 0.0, 0.0};
    const json r = run(s, problem);
    ASSERT_EQ(r.value("status", ""), "planned") << r.dump().substr(0, 600);
    EXPECT_NEAR(r["desired_speed"].get<double>(), 2.0 * (0.7 - 0.05) / 0.95, 1e-9);
    const json& plan = r["plan"];
    EXPECT_NE(plan["status"], "infeasible");
    EXPECT_EQ(plan["map"]["warm_start"], "topological_path");
    const gpa::traj::Trajectory t = gpa::test::trajectoryFrom(plan);
    EXPECT_LT((t.position(t.duration()) - vec(r["intent"]["local_target"])).norm(), 1e-6);
    EXPECT_LT((t.velocity(0.0) - Vector3d(0.5, 0, 0)).norm(), 1e-9);
    double clearance = 1e9;
    bool crossed_in_gap = false;
    for (double u = 0.0; u <= t.duration(); u += 0.002) {
      const Vector3d q = t.position(u);
      clearance = std::min(clearance, p.world.evaluate(q, 0.0).distance);
      if (std::abs(q.x() - p.x) < 0.01) {
        crossed_in_gap = crossed_in_gap || (q.y() < p.left.center.y() - p.left.radius &&
                                            q.y() > p.right.center.y() + p.right.radius);
      }
    }
    EXPECT_GE(clearance, 0.2) << "the drone (radius 0.2 m) touches a pillar";
    EXPECT_TRUE(crossed_in_gap) << "the trajectory passes the pillars through the gap";
    // throttle in the dead zone: hover, no plan
    problem["throttle"] = 0.02;
    const json hover = run(s, problem);
    EXPECT_EQ(hover["status"], "hover");
    EXPECT_EQ(hover["reason"], "throttle in the dead zone");
    EXPECT_TRUE(hover["plan"].is_null());
  }
}

TEST(GpaPlanIntent, BadInputNamesTheField) {
  std::mt19937 rng(71);
  Scene s;
  s.pose = gpa::test::poseAt(gpa::test::kDronePosition);
  s.fpv = s.depth_camera;
  const json good = intentProblem(s, gpa::test::twoPillars(), {3.0, 0.0, 1.0}, rng);
  auto errorOf = [&](json p) { return run(s, p, 2).value("error", ""); };
  json p = good;
  p.erase("gaze");
  EXPECT_NE(errorOf(p).find("gaze: give one of gaze (samples), fixation"), std::string::npos);
  p = good;
  p["rc"] = {{"pitch", 1.0}};
  EXPECT_NE(errorOf(p).find("gaze: give one of gaze (samples), fixation"), std::string::npos);
  p = good;
  p["gaze"][3]["confidence"] = 1.5;
  EXPECT_NE(errorOf(p).find("gaze[3].confidence: 1.5 is outside 0.0..1.0"), std::string::npos);
  p = good;
  p["gaze"][5]["t"] = 0.0;
  EXPECT_NE(errorOf(p).find("gaze[5].t: samples must come oldest first"), std::string::npos);
  p = good;
  p["depth"]["camera"]["width"] = 320;
  EXPECT_NE(errorOf(p).find("depth.image"), std::string::npos);
  p = good;
  p["depth"]["image"] = "missing.png";
  EXPECT_NE(errorOf(p).find("missing.png"), std::string::npos);
  p = good;
  p["intent"] = {{"topology", {{"eps", -1}}}};
  EXPECT_NE(errorOf(p).find("intent.topology.eps: must be positive, got -1"), std::string::npos);
  p = good;
  p["mode"] = "replan";
  EXPECT_NE(errorOf(p).find("throttle: missing required field"), std::string::npos);
  p["throttle"] = 1.5;
  EXPECT_NE(errorOf(p).find("throttle: 1.5 is outside 0.0..1.0"), std::string::npos);
  // The optimiser's settings inside a replan problem: errors carry the whole path.
  p["throttle"] = 0.5;
  p["optimizer"] = {{"weights", {{"collision", -1}}}};
  EXPECT_NE(errorOf(p).find("optimizer.weights.collision: must not be negative, got -1"),
            std::string::npos);
  p["optimizer"] = {{"solver", {{"memroy", 8}}}};
  EXPECT_NE(errorOf(p).find("optimizer.solver.memroy: unknown field (memory, g_epsilon,"),
            std::string::npos);
  p = good;
  p["throttle"] = 0.5;  // not a field of intent mode
  EXPECT_NE(
      errorOf(p).find("throttle: unknown field (mode, depth, fpv, pose, gaze, rc, time, intent)"),
      std::string::npos);
}

}  // namespace
