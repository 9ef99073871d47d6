// The planner facade (one replan = inputs -> Plan) and the yaw that keeps the topology in view:
// a replan through the gap the gaze chooses, checked against the true pillars; each stage's CPU
// time against its wall time and the process's CPU clock; hover without
// intent or speed; the window following the drone; yaw tracking against its rate and
// acceleration limits and the analytic bang-bang time; Algorithm 1's waypoints moved off the
// obstacles they lie too near, against brute force.
#include <gtest/gtest.h>
#include <time.h>

#include <cmath>
#include <numbers>

#include "common/intent_scenes.hpp"
#include "common/occupancy_scenes.hpp"
#include "planner/planner/planner.hpp"
#include "planner/traj/yaw.hpp"

namespace gpa::planner {
namespace {

using test::kDronePosition;

struct Rig {
  geometry::CameraModel cam;
  geometry::Pose pose = test::poseAt(kDronePosition);
  geometry::DepthImage depth;
  Planner planner{PlannerConfig{}, cam, cam};
};

intent::FilteredGaze fixationOn(const Eigen::Vector3d& p, const Rig& s) {
  intent::FilteredGaze g;
  g.state = intent::GazeState::kFixating;
  g.pixel = test::pixelOf(p, s.cam, s.pose);
  return g;
}

ReplanRequest requestFor(const Rig& s, double throttle) {
  ReplanRequest r;
  r.start.col(0) = s.pose.position;
  r.depth = &s.depth;
  r.depth_pose = s.pose;
  r.throttle = throttle;
  return r;
}

// The two pillars seen from the rig, the gaze on the gap between them, throttle 0.8.
ReplanRequest gapBetweenPillars(Rig& s, const traj::AnalyticDistanceField& world) {
  s.depth = test::renderDepth(world, s.cam, s.pose);
  s.planner.integrateDepth(s.depth, s.pose);
  ReplanRequest r = requestFor(s, 0.8);
  r.gaze = fixationOn({3.0, 0.0, 1.0}, s);
  return r;
}

TEST(Planner, ReplansThroughTheGapTheGazeChooses) {
  Rig s;
  const auto world = test::twoPillars();
  const ReplanRequest r = gapBetweenPillars(s, world);
  const Plan plan = s.planner.replan(r);
  ASSERT_EQ(plan.status, PlanStatus::kPlanned) << plan.reason;
  EXPECT_NEAR(plan.desired_speed, 2.0 * (0.8 - 0.05) / 0.95, 1e-12);
  const traj::Trajectory& t = plan.result.trajectory;
  EXPECT_LT((t.position(t.duration()) - Eigen::Vector3d(4.5, 0, 1)).norm(), 1e-6);
  double clearance = 1e9;
  for (double u = 0.0; u <= t.duration(); u += 0.002)
    clearance = std::min(clearance, world.evaluate(t.position(u), 0.0).distance);
  EXPECT_GE(clearance, 0.2);
  EXPECT_GT(plan.esdf_ms, 0.0);
  // the window sits ahead of the drone and holds start and target
  const map::VoxelBox& box = s.planner.esdf().box();
  EXPECT_TRUE((kDronePosition.array() > box.minCorner().array()).all());
  EXPECT_TRUE((Eigen::Vector3d(4.5, 0, 1).array() < box.maxCorner().array()).all());
  EXPECT_NEAR(s.planner.windowCenter(s.pose).x(), 2.25, 1e-12);
}

// Each stage's CPU time is the replanning thread's: within its wall time, and all of them within
// the process's CPU time over the call (this test is the process's only busy thread).
TEST(Planner, ReportsEachStagesCpuTimeWithinItsWallTime) {
  Rig s;
  const auto world = test::twoPillars();
  const ReplanRequest r = gapBetweenPillars(s, world);
  auto processCpuMs = [] {
    timespec t{};
    ::clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
  };
  const double before = processCpuMs();
  const Plan plan = s.planner.replan(r);
  const double process_ms = processCpuMs() - before;
  ASSERT_EQ(plan.status, PlanStatus::kPlanned) << plan.reason;
  const double stages[][2] = {{plan.esdf_cpu_ms, plan.esdf_ms},
                              {plan.intent_cpu_ms, plan.intent_ms},
                              {plan.optimize_cpu_ms, plan.optimize_ms}};
  for (const auto& [cpu, wall] : stages) {
    EXPECT_GT(cpu, 0.0);
    EXPECT_LE(cpu, wall + 0.01);
  }
  EXPECT_LE(plan.esdf_cpu_ms + plan.intent_cpu_ms + plan.optimize_cpu_ms, process_ms + 0.01);
}

TEST(Planner, HoversWithoutIntentOrSpeedAndSaysWhy) {
  Rig s;
  s.depth = test::renderDepth(test::twoPillars(), s.cam, s.pose);
  s.planner.integrateDepth(s.depth, s.pose);
  ReplanRequest r = requestFor(s, 0.02);
  r.gaze = fixationOn({3.0, 0.0, 1.0}, s);
  Plan plan = s.planner.replan(r);
  EXPECT_EQ(plan.status, PlanStatus::kHover);
  EXPECT_EQ(plan.reason, "throttle in the dead zone");
  EXPECT_FALSE(plan.optimized);
  r.throttle = 0.8;
  r.gaze->state = intent::GazeState::kLost;
  plan = s.planner.replan(r);
  EXPECT_EQ(plan.status, PlanStatus::kHover);
  EXPECT_EQ(plan.reason, "gaze lost");
  r.gaze.reset();
  r.rc = intent::RcSticks{};
  EXPECT_EQ(s.planner.replan(r).reason, "sticks centred");
  // malformed requests
  r.throttle = 1.5;
  EXPECT_THROW(s.planner.replan(r), std::invalid_argument);
  r.throttle = 0.5;
  r.depth = nullptr;
  EXPECT_THROW(s.planner.replan(r), std::invalid_argument);
}

TEST(Planner, TheRcBaselinePlansWithTheSameOptimiser) {
  Rig s;
  const auto world = test::twoPillars();
  s.depth = test::renderDepth(world, s.cam, s.pose);
  s.planner.integrateDepth(s.depth, s.pose);
  ReplanRequest r = requestFor(s, 0.6);
  r.rc = intent::RcSticks{0.0, 1.0, 0.0};  // straight ahead, into the gap
  const Plan plan = s.planner.replan(r);
  ASSERT_EQ(plan.status, PlanStatus::kPlanned) << plan.reason;
  EXPECT_EQ(plan.intent.path.path.size(), 2u);
  EXPECT_GE(plan.result.check.min_clearance, 0.2);
}

// A waypoint nearer a pillar than the radius moves to the nearest voxel centre outside the
// clearance, found here by brute force over the box with distances to the pillar's voxel centres
// computed directly; one beyond the radius and the path's ends stay.
TEST(Planner, WaypointsNearerThanTheRadiusMoveToTheNearestClearVoxel) {
  map::VoxelBox box;
  box.min_index = Eigen::Vector3i(-10, -10, 0);
  box.size = Eigen::Vector3i(20, 20, 10);
  box.resolution = 0.1;
  map::BinaryOccupancy o = test::emptyOccupancy(box);
  std::vector<Eigen::Vector3d> pillar;  // voxel centres
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x) {
        test::markPoint(o, Eigen::Vector3d(0.05 + 0.1 * x, 0.05 + 0.1 * y, 0.05 + 0.1 * z));
        pillar.push_back(Eigen::Vector3d(0.05 + 0.1 * x, 0.05 + 0.1 * y, 0.05 + 0.1 * z));
      }
  map::Esdf esdf;
  esdf.compute(o);
  auto toPillar = [&](const Eigen::Vector3d& p) {
    double d = 1e9;
    for (const Eigen::Vector3d& c : pillar) d = std::min(d, (p - c).norm());
    return d;
  };
  const double radius = 0.25, clearance = 0.35;
  const Eigen::Vector3d near(0.1 - 0.17, 0.13, 0.52), beside(0.1, 0.1 + 0.1 + 0.27, 0.5);
  std::vector<Eigen::Vector3d> path = {Eigen::Vector3d(0.1, -0.05, 0.5), near, beside,
                                       Eigen::Vector3d(-0.02, 0.1, 0.5)};
  const std::vector<Eigen::Vector3d> before = path;
  ASSERT_LT(esdf.evaluate(near, 0.0).distance, radius);
  ASSERT_GE(esdf.evaluate(beside, 0.0).distance, radius);
  EXPECT_EQ(moveWaypointsOffObstacles(path, esdf, radius, clearance), 1);
  EXPECT_EQ(path[0], before[0]);
  EXPECT_EQ(path[2], before[2]);
  EXPECT_EQ(path[3], before[3]);
  double best = 1e9;
  for (int z = 0; z < 10; ++z)
    for (int y = 0; y < 20; ++y)
      for (int x = 0; x < 20; ++x) {
        const Eigen::Vector3d c = map::voxelCenter(box.min_index + Eigen::Vector3i(x, y, z), 0.1);
        if (toPillar(c) >= clearance) best = std::min(best, (c - near).norm());
      }
  EXPECT_NEAR((path[1] - near).norm(), best, 1e-9);
  EXPECT_GE(toPillar(path[1]), clearance);
  // nothing within reach: the waypoint stays
  std::vector<Eigen::Vector3d> boxed = before;
  EXPECT_EQ(moveWaypointsOffObstacles(boxed, esdf, radius, 5.0), 0);
  EXPECT_EQ(boxed, before);
}

TEST(Planner, TheWindowFollowsTheDroneUnlessLocked) {
  Rig s;
  s.depth = test::renderDepth(test::twoPillars(), s.cam, s.pose);
  geometry::Pose moved = test::poseAt({2.0, 1.0, 1.0}, std::numbers::pi / 2);
  s.planner.integrateDepth(s.depth, moved);
  const Eigen::Vector3d c = s.planner.windowCenter(moved);
  EXPECT_LT((c - Eigen::Vector3d(2.0, 3.25, 1.0)).norm(), 1e-9);
  const map::VoxelBox& w = s.planner.grid().window();
  EXPECT_LT(std::abs(0.5 * (w.minCorner() + w.maxCorner()).y() - 3.25), 0.1);
  s.planner.moveWindow({0, 0, 1}, true);
  s.planner.integrateDepth(s.depth, moved);
  EXPECT_LT((0.5 * (s.planner.grid().window().minCorner() + s.planner.grid().window().maxCorner()) -
             Eigen::Vector3d(0, 0, 1))
                .norm(),
            0.1);
}

TEST(Yaw, FacesTheFocusAndHoldsNearIt) {
  EXPECT_NEAR(traj::topologyYaw({0, 0, 1}, {1, 1, 3}, 0.0), std::numbers::pi / 4, 1e-12);
  EXPECT_NEAR(traj::topologyYaw({0, 0, 1}, {-1, 0, 1}, 0.0), std::numbers::pi, 1e-12);
  EXPECT_EQ(traj::topologyYaw({0, 0, 1}, {0.1, 0, 5}, 0.7), 0.7);
  EXPECT_NEAR(traj::angleDifference(3.0, -3.0), 6.0 - 2 * std::numbers::pi, 1e-12);
  EXPECT_NEAR(traj::angleDifference(-3.0, 3.0), 2 * std::numbers::pi - 6.0, 1e-12);
}

TEST(Yaw, TrackingRespectsTheLimitsAndMatchesTheBangBangTime) {
  const traj::YawConfig c;  // 2 rad/s, 6 rad/s^2
  traj::YawTracker tracker(c, 0.0);
  const double target = 2.5, dt = 0.001;
  double t = 0.0, prev_rate = 0.0, max_rate = 0.0, max_accel = 0.0;
  while (std::abs(traj::angleDifference(target, tracker.yaw())) > 1e-3 && t < 10.0) {
    tracker.step(dt, target);
    t += dt;
    max_rate = std::max(max_rate, std::abs(tracker.rate()));
    max_accel = std::max(max_accel, std::abs(tracker.rate() - prev_rate) / dt);
    prev_rate = tracker.rate();
  }
  EXPECT_LE(max_rate, c.max_rate + 1e-9);
  EXPECT_LE(max_accel, c.max_accel + 1e-6);
  // trapezoid: accelerate to 2 rad/s (1/3 s), cruise, brake (1/3 s): 2.5 / 2 + 1/3 s
  EXPECT_NEAR(t, 2.5 / 2.0 + 2.0 / 6.0, 0.03);
  // then it stays, and turns the short way across +-pi
  for (int i = 0; i < 1000; ++i) tracker.step(dt, target);
  EXPECT_NEAR(tracker.yaw(), target, 1e-3);
  tracker.reset(3.0);
  tracker.step(0.01, -3.0);
  EXPECT_GT(tracker.rate(), 0.0) << "from 3 to -3 rad the short way is positive";
}

}  // namespace
}  // namespace gpa::planner
