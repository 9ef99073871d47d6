// The flight recorder (server/onboard/record/flight_recorder.hpp) fed by hand-scripted flights
// whose answers follow from the geometry: contact episodes from a scripted height over the floor
// (their start, end and duration to the tick), the end and settle rule on a scripted speed
// profile towards a goal (the goal reached at a tick worked out by hand, the end exactly
// settle_s later; the time limit otherwise), and the course's progress along a straight line of
// rings (each resolved at its plane's crossing, a miss beside one), with the plans' targets, the
// FPV views' rate and the distance flown.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <optional>
#include <vector>

#include "server/onboard/record/flight_recorder.hpp"

namespace gpa::eval {
namespace {

using Eigen::Vector3d;

constexpr double kDt = 0.01;  // the 100 Hz control tick

sim::Primitive ring(const std::string& id, const Vector3d& center) {
  sim::Primitive p;
  p.id = id;
  p.shape = sim::Ring{center, Vector3d::UnitX(), 0.5, 0.1};
  return p;
}

sim::Scenario emptyScenario() {
  sim::Scenario s;
  s.name = "test";
  s.world = sim::World(sim::Aabb{Vector3d(-10, -20, -1), Vector3d(40, 20, 6)});
  return s;
}

RecorderConfig recorderConfig(double time_limit = 60.0) {
  RecorderConfig c;
  c.time_limit_s = time_limit;
  c.metrics.drone_radius = 0.2;
  return c;
}

link::VehicleState at(const Vector3d& p, const Vector3d& v = Vector3d::Zero()) {
  link::VehicleState s;
  s.position = p;
  s.velocity = v;
  return s;
}

TEST(FlightRecorder, ContactEpisodesFollowTheScriptedClearance) {
  sim::Scenario sc = emptyScenario();
  sc.world.addFloor();
  FlightRecorder r(sc, recorderConfig());
  // Clearance = height - 0.2 over the floor, one value per tick from t = 0.
  const std::vector<double> clearance = {0.3, 0.1,   -0.05, -0.1, -0.02, 0.05,
                                         0.2, -0.01, -0.03, 0.1,  -0.04};
  std::vector<int> began;
  for (std::size_t k = 0; k < clearance.size(); ++k) {
    const TickRecord t =
        r.tick(k * kDt, at(Vector3d(0, 0, clearance[k] + 0.2)), std::nullopt, false);
    EXPECT_NEAR(t.clearance, clearance[k], 1e-12) << k;
    EXPECT_EQ(sc.world.primitive(t.primitive).id, "floor");
    if (t.contact_began) began.push_back(static_cast<int>(k));
  }
  EXPECT_EQ(began, (std::vector<int>{2, 7, 10}));
  ASSERT_EQ(r.collisions(), 3);
  const std::vector<ContactEpisode>& e = r.contacts();
  // Ticks 2-4 in contact, out at 5; 7-8, out at 9; 10 to the end, still in contact.
  EXPECT_NEAR(e[0].start, 0.02, 1e-12);
  ASSERT_TRUE(e[0].end);
  EXPECT_NEAR(*e[0].end, 0.05, 1e-12);
  EXPECT_NEAR(*e[0].duration(), 0.03, 1e-12);
  EXPECT_NEAR(e[0].min_clearance, -0.1, 1e-12);
  EXPECT_EQ(sc.world.primitive(e[0].primitive).id, "floor");
  EXPECT_NEAR(e[1].start, 0.07, 1e-12);
  EXPECT_NEAR(*e[1].end, 0.09, 1e-12);
  EXPECT_NEAR(*e[1].duration(), 0.02, 1e-12);
  EXPECT_NEAR(e[1].min_clearance, -0.03, 1e-12);
  EXPECT_NEAR(e[2].start, 0.10, 1e-12);
  EXPECT_FALSE(e[2].end);
  EXPECT_FALSE(e[2].duration());
  ASSERT_TRUE(r.minClearance());
  EXPECT_NEAR(*r.minClearance(), -0.1, 1e-12);
  ASSERT_TRUE(r.clearance());
  EXPECT_NEAR(*r.clearance(), -0.04, 1e-12);
  // The metrics count the same runs over the same samples.
  MetricsConfig m;
  m.drone_radius = 0.2;
  EXPECT_EQ(collisions(sc.world, r.samples(), m).episodes, 3);
  EXPECT_EQ(r.metrics().collisions, 3);
}

// Along x at 1 m from the floor: 1 m/s^2 from rest for 2 s (x = t^2 / 2, 2 m), then 2 m/s
// (x = 2 + 2 (t - 2)). The goal (radius 1) at x = 10.005 is reached at the first tick with
// x >= 9.005, t >= 5.5025: t = 5.51; the ring at x = 5.003 is crossed at t = 3.5015.
Vector3d profile(double t) {
  return Vector3d(t <= 2.0 ? 0.5 * t * t : 2.0 + 2.0 * (t - 2.0), 0.0, 1.0);
}
Vector3d profileVelocity(double t) { return Vector3d(t <= 2.0 ? t : 2.0, 0.0, 0.0); }

sim::Scenario goalScenario(double goal_x) {
  sim::Scenario sc = emptyScenario();
  sc.course = {sc.world.add(ring("ring", Vector3d(5.003, 0, 1)))};
  sc.task.goal = sim::Goal{Vector3d(goal_x, 0, 1), 1.0};
  return sc;
}

// Flies the profile as a live loop does (the course tracked at 10 Hz) until the recorder says
// it ended; returns the tick it ended at.
long flyProfile(FlightRecorder& r) {
  for (long k = 0; k < 100000; ++k) {
    const double t = k * kDt;
    r.tick(t, at(profile(t), profileVelocity(t)), link::ThrottleSample{t, 1.0}, true);
    if (k % 10 == 0) r.trackCourse();
    if (!r.end(t).empty()) return k;
  }
  return -1;
}

TEST(FlightRecorder, TheFlightEndsSettleSecondsAfterTheGoalIsReached) {
  const sim::Scenario sc = goalScenario(10.005);
  FlightRecorder r(sc, recorderConfig());
  const long end = flyProfile(r);
  ASSERT_TRUE(r.finishTime());
  EXPECT_NEAR(*r.finishTime(), 5.51, 1e-9);
  ASSERT_TRUE(r.doneAt());
  EXPECT_NEAR(*r.doneAt(), 5.51, 1e-9);
  EXPECT_EQ(end, 601);  // 5.51 + 0.5 s
  EXPECT_EQ(r.end(end * kDt), "finished");
  EXPECT_EQ(r.end((end - 1) * kDt), "");
  EXPECT_EQ(r.samples().size(), 602u);
  ASSERT_EQ(r.course().resolved, 1);
  EXPECT_TRUE(r.course().elements[0].success);
  EXPECT_NEAR(r.course().elements[0].time, 3.5015, 1e-9);
  EXPECT_NEAR(r.samples().back().desired_speed, 2.0,
              1e-12);  // full throttle: ThrottleConfig's max_speed
  EXPECT_TRUE(r.samples().back().flying);
  // The metrics over the same trace agree.
  const TrialMetrics m = r.metrics();
  ASSERT_TRUE(m.finish_time_s);
  EXPECT_NEAR(*m.finish_time_s, 5.51, 1e-9);
  EXPECT_NEAR(m.max_speed, 2.0, 1e-12);
}

TEST(FlightRecorder, WithoutTheGoalTheTimeLimitEndsTheFlight) {
  const sim::Scenario sc = goalScenario(30.0);  // out of reach at 4 s
  FlightRecorder r(sc, recorderConfig(4.0));
  const long end = flyProfile(r);
  EXPECT_EQ(end, 400);
  EXPECT_EQ(r.end(end * kDt), "time limit");
  EXPECT_EQ(r.end(3.99), "");
  EXPECT_FALSE(r.finishTime());
  EXPECT_FALSE(r.doneAt());
  EXPECT_TRUE(r.course().complete());  // the ring is behind, the goal not reached
}

TEST(FlightRecorder, DoneEndsTheFlightSettleSecondsLaterAndTheFirstCallCounts) {
  const sim::Scenario sc = goalScenario(30.0);
  RecorderConfig c = recorderConfig();
  c.settle_s = 0.25;
  FlightRecorder r(sc, c);
  r.done(2.0);
  r.done(3.0);
  EXPECT_EQ(r.end(2.24), "");
  EXPECT_EQ(r.end(2.25), "finished");
  EXPECT_EQ(r.end(2.25 - 0.5e-9), "finished");  // a tick within 1e-9 s is at it
  EXPECT_EQ(r.end(2.25 - 2e-9), "");
  EXPECT_EQ(r.end(60.0), "finished");  // done before the time limit: finished
}

TEST(FlightRecorder, TheCourseProgressesAlongAStraightLine) {
  sim::Scenario sc = emptyScenario();
  sc.course = {
      sc.world.add(ring("a", Vector3d(2.003, 0, 1))),
      sc.world.add(ring("b", Vector3d(4.003, 0, 1))),
      sc.world.add(ring("c", Vector3d(6.003, 0.8, 1)))};  // c's opening (0.5 m) is beside the line
  FlightRecorder r(sc, recorderConfig());
  r.start(0.0, Vector3d(0, 0, 1), 0.0);  // at rest, then 1 m/s along x from the first tick
  traj::Piece piece;  // a straight plan 1.02 s long: 21 steps of 0.0486 s, 22 points
  piece.duration = 1.02;
  piece.coeffs.row(0) = Eigen::RowVector3d(0, 0, 1);
  piece.coeffs.row(1) = Eigen::RowVector3d(1, 0, 0);
  const traj::Trajectory plan({piece});
  struct Expected {
    double t;
    int resolved, passed, next;
  };
  const std::vector<Expected> checks = {
      {1.0, 0, 0, 0}, {3.0, 1, 1, 1}, {5.0, 2, 2, 2}, {7.0, 3, 2, -1}};
  std::size_t check = 0;
  int planned = 0;
  for (long k = 1; k <= 700; ++k) {
    const double t = k * kDt;
    r.tick(t, at(Vector3d(t, 0, 1), Vector3d(1, 0, 0)), std::nullopt, true);
    if (k % 100 == 0) {  // a replan every second
      ++planned;
      ASSERT_TRUE(r.newPlan(planned));
      EXPECT_FALSE(r.newPlan(planned));
      r.trackCourse();
      r.plan(t, r.nextElement(), plan);
    }
    if (check < checks.size() && std::abs(t - checks[check].t) < 1e-9) {
      const CourseResult& c = r.trackCourse();
      EXPECT_EQ(c.resolved, checks[check].resolved) << "t = " << t;
      EXPECT_EQ(c.passed, checks[check].passed) << "t = " << t;
      EXPECT_EQ(r.nextElement(), checks[check].next) << "t = " << t;
      ++check;
    }
  }
  EXPECT_EQ(check, checks.size());
  const CourseResult& c = r.course();
  ASSERT_EQ(c.total, 3);
  EXPECT_TRUE(c.complete());
  EXPECT_NEAR(c.elements[0].time, 2.003, 1e-9);
  EXPECT_NEAR(c.elements[1].time, 4.003, 1e-9);
  EXPECT_NEAR(c.elements[2].time, 6.003, 1e-9);
  EXPECT_FALSE(c.elements[2].success);
  // Without a goal the course is finished when its last element is resolved: done then, the
  // end settle_s later.
  ASSERT_TRUE(r.finishTime());
  EXPECT_NEAR(*r.finishTime(), 6.003, 1e-9);
  EXPECT_EQ(r.end(6.50), "");
  EXPECT_EQ(r.end(6.51), "finished");
  // The plans: one a second, each for the element next then.
  const std::vector<PlannedPath>& plans = r.trace().plans;
  ASSERT_EQ(plans.size(), 7u);
  const std::vector<int> targets = {0, 0, 1, 1,
                                    2, 2, -1};  // at t = 2, 4, 6 s the plane is 3 mm ahead
  for (std::size_t i = 0; i < plans.size(); ++i) {
    EXPECT_EQ(plans[i].target, targets[i]) << i;
    EXPECT_NEAR(plans[i].t, (i + 1) * 1.0, 1e-9);
  }
  ASSERT_EQ(plans[0].points.size(), 22u);
  EXPECT_NEAR((plans[0].points.front() - Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((plans[0].points.back() - Vector3d(1.02, 0, 1)).norm(), 0.0, 1e-12);
  // The samples: the rest and 700 ticks; 7 m flown; the views at 30 Hz from the first tick, each
  // at the first tick at or after its time: t = 0.01 and then n / 30 s for n = 1..210.
  EXPECT_EQ(r.samples().size(), 701u);
  EXPECT_NEAR(r.distance(), 7.0, 1e-9);
  EXPECT_EQ(r.trace().views.size(), 211u);
  EXPECT_NEAR(r.trace().views[0].t, 0.01, 1e-12);
  EXPECT_NEAR(r.trace().views[1].t, 0.04, 1e-12);  // the first tick at or after 1/30 s
}

TEST(FlightRecorder, BadConfigsAreRefusedNamingTheField) {
  const sim::Scenario sc = emptyScenario();
  RecorderConfig c = recorderConfig();
  c.fpv_rate = 0.0;
  EXPECT_EQ(validate(c), "fpv_rate: must be positive");
  EXPECT_THROW(FlightRecorder(sc, c), std::invalid_argument);
  c = recorderConfig();
  c.settle_s = -1.0;
  EXPECT_EQ(validate(c), "settle_s: must not be negative");
  c = recorderConfig();
  c.time_limit_s = 0.0;
  EXPECT_EQ(validate(c), "time_limit_s: must be positive");
  c = recorderConfig();
  c.metrics.drone_radius = -1.0;
  EXPECT_EQ(validate(c).rfind("metrics.drone_radius", 0), 0u);
}

}  // namespace
}  // namespace gpa::eval
