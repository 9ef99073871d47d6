// The per-trial metrics on hand-made worlds and traces whose answers follow from the geometry:
// straight passes through and beside rings and gates, the course order, far and backward
// crossings, finish times, speed statistics with analytic means, contact episodes against a
// cylinder and the floor, topology switches of hand-drawn plans, and a surprise box emerging from
// behind a wall, checked against the sight line over the wall's edge.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "server/onboard/record/metrics.hpp"

using namespace gpa;
using namespace gpa::eval;
using Eigen::Vector3d;
using sim::Aabb;
using sim::World;

namespace {

constexpr double kDt = 0.01;  // the 100 Hz control tick

sim::Primitive prim(const std::string& id, sim::Shape shape, bool surprise = false) {
  sim::Primitive p;
  p.id = id;
  p.shape = std::move(shape);
  p.surprise = surprise;
  return p;
}

World emptyWorld() { return World(Aabb{Vector3d(-10, -20, -1), Vector3d(30, 20, 6)}); }

sim::Ring ring(const Vector3d& c, double inner = 0.5) {
  return sim::Ring{c, Vector3d::UnitX(), inner, 0.1};
}

// Appends a straight leg from the last sample (or `from`) to b at a constant speed, one sample per
// tick; the leg's length must be a whole number of ticks.
void leg(std::vector<TraceSample>& s, const Vector3d& b, double v,
         const Vector3d& from = Vector3d::Zero(), double t0 = 0.0) {
  if (s.empty()) s.push_back({t0, from, Vector3d::Zero(), v, true});
  const Vector3d a = s.back().position;
  const double t = s.back().t;
  const int n = static_cast<int>(std::lround((b - a).norm() / (v * kDt)));
  const Vector3d vel = (b - a).normalized() * v;
  s.back().velocity = vel;
  for (int k = 1; k <= n; ++k) s.push_back({t + k * kDt, a + (b - a) * k / n, vel, v, true});
}

std::vector<TraceSample> line(const Vector3d& a, const Vector3d& b, double v, double t0 = 0.0) {
  std::vector<TraceSample> s;
  leg(s, b, v, a, t0);
  return s;
}

// A polyline planned path sampled about every 0.1 m.
PlannedPath plan(int target, std::initializer_list<Vector3d> corners) {
  PlannedPath p;
  p.target = target;
  const std::vector<Vector3d> c(corners);
  p.points.push_back(c.front());
  for (std::size_t i = 1; i < c.size(); ++i) {
    const int n = std::max(1, static_cast<int>(std::ceil((c[i] - c[i - 1]).norm() / 0.1)));
    for (int k = 1; k <= n; ++k) p.points.push_back(c[i - 1] + (c[i] - c[i - 1]) * k / n);
  }
  return p;
}

}  // namespace

// ---- The course
// ----------------------------------------------------------------------------------

TEST(MetricsCourse, StraightPassThroughTheCentreIsASuccessWithTheInnerRadiusAsClearance) {
  World w = emptyWorld();
  const int r = w.add(prim("ring", ring(Vector3d(5.003, 0, 1))));
  const CourseResult c = course(w, {r}, line(Vector3d(0, 0, 1), Vector3d(10, 0, 1), 1.0, 100.0));
  ASSERT_EQ(c.elements.size(), 1u);
  const ElementResult& e = c.elements[0];
  EXPECT_TRUE(e.resolved);
  EXPECT_TRUE(e.success);
  EXPECT_NEAR(e.clearance, 0.5, 1e-9);
  EXPECT_NEAR(e.time, 5.003, 1e-9);  // interpolated in the segment, relative to the first sample
  EXPECT_NEAR((e.point - Vector3d(5.003, 0, 1)).norm(), 0.0, 1e-9);
  EXPECT_EQ(c.passed, 1);
  EXPECT_TRUE(c.complete());
  ASSERT_TRUE(c.success_rate);
  EXPECT_DOUBLE_EQ(*c.success_rate, 1.0);
}

TEST(MetricsCourse, PassOffCentreOfTheOpeningIsAMiss) {
  World w = emptyWorld();
  const int r = w.add(prim("ring", ring(Vector3d(5, 0, 1), 0.5)));
  const CourseResult c = course(w, {r}, line(Vector3d(0, 0.7, 1), Vector3d(10, 0.7, 1), 1.0));
  EXPECT_TRUE(c.elements[0].resolved);
  EXPECT_FALSE(c.elements[0].success);
  EXPECT_NEAR(c.elements[0].clearance, -0.2, 1e-9);
  EXPECT_EQ(c.passed, 0);
  EXPECT_DOUBLE_EQ(*c.success_rate, 0.0);
}

TEST(MetricsCourse, ElementsCountOnlyInOrder) {
  World w = emptyWorld();
  const int first = w.add(prim("first", ring(Vector3d(10, 0, 1))));
  const int second = w.add(prim("second", ring(Vector3d(5, 0, 1))));
  // Out along x through `second` (not current yet), then `first`; back (backward crossings), out
  // again.
  std::vector<TraceSample> s = line(Vector3d(0, 0, 1), Vector3d(15, 0, 1), 1.0);
  CourseResult c = course(w, {first, second}, s);
  EXPECT_TRUE(c.elements[0].success);
  EXPECT_NEAR(c.elements[0].time, 10.0, 1e-9);
  EXPECT_FALSE(c.elements[1].resolved);
  EXPECT_DOUBLE_EQ(*c.success_rate, 0.5);
  leg(s, Vector3d(0, 0, 1), 1.0);
  EXPECT_FALSE(course(w, {first, second}, s).elements[1].resolved);  // backward does not count
  leg(s, Vector3d(15, 0, 1), 1.0);
  c = course(w, {first, second}, s);
  EXPECT_TRUE(c.elements[1].success);
  EXPECT_NEAR(c.elements[1].time, 15.0 + 15.0 + 5.0, 1e-9);
  EXPECT_DOUBLE_EQ(*c.success_rate, 1.0);
}

TEST(MetricsCourse, AFarCrossingOfThePlaneOrABackwardOneDoesNotResolve) {
  World w = emptyWorld();
  const int r = w.add(prim("ring", ring(Vector3d(5, 0, 1))));
  // 4 m beside the centre (beyond pass_search_radius 3): no attempt.
  std::vector<TraceSample> s = line(Vector3d(0, 4, 1), Vector3d(10, 4, 1), 1.0);
  EXPECT_FALSE(course(w, {r}, s).elements[0].resolved);
  EXPECT_DOUBLE_EQ(*course(w, {r}, s).success_rate, 0.0);
  // 2.9 m beside it: an attempt, a miss.
  EXPECT_TRUE(
      course(w, {r}, line(Vector3d(0, 2.9, 1), Vector3d(10, 2.9, 1), 1.0)).elements[0].resolved);
  // Backwards through the centre: nothing.
  EXPECT_FALSE(
      course(w, {r}, line(Vector3d(10, 0, 1), Vector3d(0, 0, 1), 1.0)).elements[0].resolved);
  // The far crossing, back (backward, far), then through the centre: resolved by the last pass
  // only.
  leg(s, Vector3d(0, 4, 1), 1.0);
  leg(s, Vector3d(0, 0, 1), 1.0);
  leg(s, Vector3d(10, 0, 1), 1.0);
  const CourseResult c = course(w, {r}, s);
  EXPECT_TRUE(c.elements[0].success);
  EXPECT_NEAR(c.elements[0].time, 10 + 10 + 4 + 5, 1e-9);
}

TEST(MetricsCourse, AGateTurnedAboutZ) {
  World w = emptyWorld();
  // Yaw 90 deg: the forward normal is +y; opening 2 m wide, 1.5 m high about (0, 5, 1.5).
  const int g = w.add(prim(
      "gate", sim::Gate{Vector3d(0, 5, 1.5), std::numbers::pi / 2, 2.0, 1.5, 0.1, 0.1, false}));
  const CourseResult c = course(w, {g}, line(Vector3d(0.8, 0, 1.5), Vector3d(0.8, 10, 1.5), 1.0));
  EXPECT_TRUE(c.elements[0].success);
  EXPECT_NEAR(c.elements[0].clearance, 0.2, 1e-9);  // 1 m half width - 0.8 m
  EXPECT_NEAR(c.elements[0].time, 5.0, 1e-9);
  // Along x it never crosses the gate's plane.
  EXPECT_FALSE(
      course(w, {g}, line(Vector3d(-5, 3, 1.5), Vector3d(5, 3, 1.5), 1.0)).elements[0].resolved);
}

TEST(MetricsCourse, EmptyCourseHasNoSuccessRate) {
  const World w = emptyWorld();
  const CourseResult c = course(w, {}, line(Vector3d(0, 0, 1), Vector3d(1, 0, 1), 1.0));
  EXPECT_FALSE(c.success_rate);
  EXPECT_TRUE(c.complete());
}

TEST(MetricsCourse, NotACourseElementThrows) {
  World w = emptyWorld();
  const int b = w.add(prim("box", sim::Box{Vector3d(5, 0, 1), Vector3d::Ones(), 0.0}));
  EXPECT_THROW(course(w, {b}, line(Vector3d(0, 0, 1), Vector3d(1, 0, 1), 1.0)),
               std::invalid_argument);
  MetricsConfig bad;
  bad.visibility_grid = 0;
  EXPECT_NE(validate(bad), "");
  EXPECT_EQ(validate(MetricsConfig{}), "");
  EXPECT_THROW(course(w, {}, {}, bad), std::invalid_argument);
}

// ---- Finish time
// -----------------------------------------------------------------------------------

TEST(MetricsFinish, WithAndWithoutGoalAndUnfinished) {
  World w = emptyWorld();
  const int r = w.add(prim("ring", ring(Vector3d(5.005, 0, 1))));
  const std::vector<TraceSample> s = line(Vector3d(0, 0, 1), Vector3d(10, 0, 1), 1.0, 7.0);
  const CourseResult c = course(w, {r}, s);
  // No goal: the course's last crossing.
  ASSERT_TRUE(finishTime(c, std::nullopt, s));
  EXPECT_NEAR(*finishTime(c, std::nullopt, s), 5.005, 1e-9);
  // Goal at x = 9, radius 0.995: the first sample at x >= 8.005, i.e. x = 8.01.
  const sim::Goal goal{Vector3d(9, 0, 1), 0.995};
  ASSERT_TRUE(finishTime(c, goal, s));
  EXPECT_NEAR(*finishTime(c, goal, s), 8.01, 1e-9);
  // A goal never reached; a goal visited before the course is done does not count.
  EXPECT_FALSE(finishTime(c, sim::Goal{Vector3d(20, 0, 1), 1.0}, s));
  EXPECT_FALSE(finishTime(c, sim::Goal{Vector3d(3, 0, 1), 1.0}, s));
  // The course not finished: no finish time, with or without a goal.
  const std::vector<TraceSample> part = line(Vector3d(0, 0, 1), Vector3d(4, 0, 1), 1.0);
  const CourseResult cp = course(w, {r}, part);
  EXPECT_FALSE(finishTime(cp, std::nullopt, part));
  EXPECT_FALSE(finishTime(cp, sim::Goal{Vector3d(3, 0, 1), 1.0}, part));
  // An empty course: the goal alone; without one there is nothing to finish.
  const CourseResult ce = course(w, {}, s);
  EXPECT_NEAR(*finishTime(ce, sim::Goal{Vector3d(3, 0, 1), 0.995}, s), 2.01, 1e-9);
  EXPECT_FALSE(finishTime(ce, std::nullopt, s));
}

// ---- Speed
// -------------------------------------------------------------------------------------------

TEST(MetricsSpeed, ConstantCruiseAfterARampFromRest) {
  // The ramp 0 -> 1.5 m/s over 1 s (mid-tick values 1.5 (k + 0.5) / 100), then 500 ticks at 1.5.
  std::vector<TraceSample> s;
  for (int k = 0; k < 100; ++k)
    s.push_back({k * kDt, Vector3d::Zero(), Vector3d(0, 1.5 * (k + 0.5) / 100, 0), 1.5, true});
  for (int k = 100; k < 600; ++k)
    s.push_back({k * kDt, Vector3d::Zero(), Vector3d(1.5, 0, 0), 1.5, true});
  // Hovering samples (not flying) are not cruise, whatever their speed.
  for (int k = 600; k < 650; ++k)
    s.push_back({k * kDt, Vector3d::Zero(), Vector3d(0, 0, 2.0), 1.5, false});

  MetricsConfig exact;
  exact.cruise_fraction = 1.0;  // cruise from the first sample at the full desired speed
  SpeedResult r = speed(s, exact);
  EXPECT_DOUBLE_EQ(*r.mean, 1.5);
  EXPECT_DOUBLE_EQ(*r.stddev, 0.0);
  EXPECT_DOUBLE_EQ(*r.mean_desired, 1.5);
  EXPECT_EQ(r.cruise_samples, 500);
  EXPECT_NEAR(*r.cruise_start, 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.max, 2.0);

  // Default 0.9: the ramp's last 10 ticks (1.5 * 90.5 / 100 >= 1.35 first) are cruise too.
  r = speed(s);
  EXPECT_EQ(r.cruise_samples, 510);
  EXPECT_NEAR(*r.cruise_start, 0.90, 1e-12);
  const double mean = (10 * 1.5 * 0.95 + 500 * 1.5) / 510;
  double var = 500 * std::pow(1.5 - mean, 2);
  for (int k = 90; k < 100; ++k) var += std::pow(1.5 * (k + 0.5) / 100 - mean, 2);
  EXPECT_NEAR(*r.mean, mean, 1e-12);
  EXPECT_NEAR(*r.stddev, std::sqrt(var / 510), 1e-12);
  double error = 0.0;  // against the desired 1.5, not the mean
  for (int k = 90; k < 100; ++k) error += std::pow(1.5 * (k + 0.5) / 100 - 1.5, 2);
  EXPECT_NEAR(*r.rms_error, std::sqrt(error / 510), 1e-12);
}

TEST(MetricsSpeed, SinusoidalSpeedHasTheAnalyticMeanAndDeviation) {
  // |v| = 1.5 + 0.3 sin(2 pi t / 2 s) over 10 whole periods, the direction turning as it goes.
  std::vector<TraceSample> s;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * kDt, v = 1.5 + 0.3 * std::sin(std::numbers::pi * t), a = 0.1 * t;
    s.push_back({t, Vector3d::Zero(), v * Vector3d(std::cos(a), std::sin(a), 0), 1.5, true});
  }
  const SpeedResult r = speed(s);
  EXPECT_EQ(r.cruise_samples, 2000);
  EXPECT_NEAR(*r.mean, 1.5, 1e-12);
  EXPECT_NEAR(*r.stddev, 0.3 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(*r.rms_error, 0.3 / std::sqrt(2.0), 1e-12);  // the desired speed is the mean
  EXPECT_NEAR(r.max, 1.8, 1e-12);
}

TEST(MetricsSpeed, NeverFlyingHasNoCruise) {
  std::vector<TraceSample> s = line(Vector3d::Zero(), Vector3d(1, 0, 0), 1.0);
  for (TraceSample& x : s) x.flying = false;
  const SpeedResult r = speed(s);
  EXPECT_FALSE(r.mean);
  EXPECT_FALSE(r.stddev);
  EXPECT_EQ(r.cruise_samples, 0);
  EXPECT_DOUBLE_EQ(r.max, 1.0);
}

// ---- Collisions
// ----------------------------------------------------------------------------------------

TEST(MetricsCollisions, TwoDipsIntoACylinder) {
  World w = emptyWorld();
  w.add(prim("pole", sim::Cylinder{Eigen::Vector2d(0, 0), 0.5, 0.0, 3.0}));
  // Past the axis at 0.6 m (0.1 m from the surface: contact), out of reach, back at 0.65 m.
  std::vector<TraceSample> s = line(Vector3d(-3, 0.6, 1), Vector3d(3, 0.6, 1), 1.0);
  leg(s, Vector3d(3, 0.65, 1), 0.05);
  leg(s, Vector3d(-3, 0.65, 1), 1.0);
  const CollisionResult c = collisions(w, s);
  EXPECT_EQ(c.episodes, 2);
  ASSERT_TRUE(c.min_clearance);
  EXPECT_NEAR(*c.min_clearance, 0.6 - 0.5 - 0.2, 1e-9);
  EXPECT_EQ(w.primitive(c.min_primitive).id, "pole");
  EXPECT_NEAR(c.min_time, 3.0, 1e-9);
  // Beyond the drone's radius: no contact, the clearance positive.
  const CollisionResult far = collisions(w, line(Vector3d(-3, 0.75, 1), Vector3d(3, 0.75, 1), 1.0));
  EXPECT_EQ(far.episodes, 0);
  EXPECT_NEAR(*far.min_clearance, 0.05, 1e-9);
  EXPECT_FALSE(collisions(w, {}).min_clearance);
}

TEST(MetricsCollisions, TheFloorCounts) {
  World w = emptyWorld();
  w.addFloor();
  std::vector<TraceSample> s = line(Vector3d(0, 0, 1), Vector3d(1, 0, 0.15), 0.5);
  leg(s, Vector3d(2, 0, 1), 0.5);
  const CollisionResult c = collisions(w, s);
  EXPECT_EQ(c.episodes, 1);
  EXPECT_NEAR(*c.min_clearance, 0.15 - 0.2, 1e-9);
  EXPECT_EQ(w.primitive(c.min_primitive).id, "floor");
}

// ---- Topological stability
// -------------------------------------------------------------------------------

TEST(MetricsStability, SwitchesBetweenThroughAndAround) {
  World w = emptyWorld();
  const int r = w.add(prim("ring", ring(Vector3d(5, 0, 1))));
  const PlannedPath through = plan(0, {Vector3d(0, 0, 1), Vector3d(8, 0, 1)});
  const PlannedPath around = plan(0, {Vector3d(0, 0, 1), Vector3d(5, 2, 1), Vector3d(8, 0, 1)});
  const PlannedPath shorter =
      plan(0, {Vector3d(0, 0, 1), Vector3d(3, 0, 1)});  // not at the plane yet
  const PlannedPath wide =
      plan(0, {Vector3d(0, 0, 1), Vector3d(5, 4, 1), Vector3d(8, 0, 1)});  // beyond 3 m
  PlannedPath untargeted = around;
  untargeted.target = -1;

  StabilityResult s = topologicalStability(w, {r}, {through, around, through, around});
  EXPECT_EQ(s.switches, std::vector<int>{2});
  EXPECT_EQ(s.total, 2);
  ASSERT_TRUE(s.stability);
  EXPECT_DOUBLE_EQ(*s.stability, 0.5);  // N / 2 with N = 1

  // The first plan counts when inconsistent; a repeat, an undetermined plan between and an
  // untargeted one change nothing.
  s = topologicalStability(w, {r}, {around, around, shorter, wide, around, untargeted, through});
  EXPECT_EQ(s.total, 1);
  EXPECT_DOUBLE_EQ(*s.stability, 1.0);

  s = topologicalStability(w, {r}, {shorter, through, wide, through, untargeted});
  EXPECT_EQ(s.total, 0);
  EXPECT_FALSE(s.stability);  // no switch: infinitely stable
}

TEST(MetricsStability, CountsPerElement) {
  World w = emptyWorld();
  const int a = w.add(prim("a", ring(Vector3d(5, 0, 1))));
  const int b = w.add(prim("b", ring(Vector3d(10, 1, 1))));
  const PlannedPath a_around =
      plan(0, {Vector3d(0, 0, 1), Vector3d(5, -1.5, 1), Vector3d(10, 1, 1)});
  const PlannedPath a_through = plan(0, {Vector3d(0, 0, 1), Vector3d(5, 0, 1), Vector3d(10, 1, 1)});
  // The same path aimed at b goes through b: consistent for b.
  PlannedPath b_through = a_around;
  b_through.target = 1;
  const PlannedPath b_around = plan(1, {Vector3d(6, 0, 1), Vector3d(10, 2, 1), Vector3d(12, 1, 1)});
  const StabilityResult s = topologicalStability(
      w, {a, b}, {a_through, a_around, a_around, b_through, b_around, b_through, b_around});
  EXPECT_EQ(s.switches, (std::vector<int>{1, 2}));
  EXPECT_EQ(s.total, 3);
  EXPECT_DOUBLE_EQ(*s.stability, 2.0 / 3.0);
}

// ---- First seen
// --------------------------------------------------------------------------------------------

namespace {

// A wall x in [0, 10], y in [0.5, 0.7] (4 m high) hides a surprise box x in [14, 15], y in
// [1.5, 2.5], z in [0.5, 1.5] from a camera flying along y = 0 at z = 1 facing +x. A sight line
// from (s, 0) to (X, Y) is blocked when it is at y >= 0.5 at x = 10 (it then enters the wall's near
// face), so in tangent terms tau = y / (x - s) the box's point is hidden while tau >= 0.5 / (10 -
// s). Its corner (14, 2.5) has the largest tau, 2.5 / (14 - s): it clears at s = 9; its least
// hidden point (15, 1.5) clears at s = 7.5.
struct WallScene {
  World w = emptyWorld();
  int hidden = -1, ahead = -1, aside = -1;
  WallScene() {
    w.addFloor();
    w.add(prim("wall", sim::Box{Vector3d(5, 0.6, 2), Vector3d(10, 0.2, 4), 0.0}));
    hidden = w.add(prim("hidden", sim::Box{Vector3d(14.5, 2, 1), Vector3d(1, 1, 1), 0.0}, true));
    aside = w.add(prim("aside", sim::Box{Vector3d(10, -10, 1), Vector3d(1, 1, 1), 0.0},
                       true));  // > 39.6 deg off axis
    ahead =
        w.add(prim("ahead", sim::Box{Vector3d(20, -1.5, 1), Vector3d(0.5, 0.5, 0.5), 0.0}, true));
  }
};

constexpr double kSpacing = 0.05;  // m between views (t = s)

std::vector<FpvView> flight(double yaw = 0.0) {
  std::vector<FpvView> v;
  for (int k = 0; k <= 140; ++k) {  // s = 5 ... 12
    FpvView f;
    f.t = 5.0 + k * kSpacing;
    f.pose.position = Vector3d(f.t, 0, 1);
    f.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
    v.push_back(f);
  }
  return v;
}

double distanceToHidden(double s) {
  return std::hypot(14.0 - s, 1.5);
}  // nearest point (14, 1.5, 1)

}  // namespace

TEST(MetricsFirstSeen, ABoxEmergingFromBehindAWall) {
  const WallScene scene;
  const geometry::CameraModel fpv;
  // Every grid ray unblocked (fraction 1): at the latest the first view after s = 9; at the
  // earliest when the sight line over the edge is one grid cell inside the box's projected
  // rectangle (its outermost rays lie inside the rectangle, whose extreme tangents are 2.5/(14-s)
  // and 1.5/(15-s)).
  MetricsConfig all;
  all.fully_visible_fraction = 1.0;
  auto cellInside = [&](double s) {
    const double hi = 2.5 / (14 - s), lo = 1.5 / (15 - s);
    return 0.5 / (10 - s) - (hi - (hi - lo) / all.visibility_grid);
  };
  double a = 7.5, b = 9.0;  // bisection for cellInside = 0 (negative below, positive above)
  for (int i = 0; i < 60; ++i) (cellInside(0.5 * (a + b)) < 0 ? a : b) = 0.5 * (a + b);
  const double s_lo = a;
  ASSERT_GT(s_lo, 8.9);

  std::vector<FirstSeen> f = firstSeen(scene.w, flight(), fpv, all);
  ASSERT_EQ(f.size(), 3u);  // the surprise obstacles in world order
  EXPECT_EQ(f[0].id, "hidden");
  EXPECT_EQ(f[1].id, "aside");
  EXPECT_EQ(f[2].id, "ahead");
  ASSERT_TRUE(f[0].distance);
  const double s_all = 5.0 + *f[0].time;
  EXPECT_GE(s_all, s_lo - 1e-9);
  EXPECT_LE(s_all, 9.0 + kSpacing + 1e-9);
  EXPECT_NEAR(*f[0].distance, distanceToHidden(s_all), 1e-9);
  EXPECT_FALSE(f[1].distance);  // outside the field of view all along
  ASSERT_TRUE(f[2].distance);   // in plain view from the first frame
  EXPECT_NEAR(*f[2].time, 0.0, 1e-12);
  EXPECT_NEAR(*f[2].distance, std::hypot(19.75 - 5.0, 1.25), 1e-9);

  // The default 90 %: between the first point clearing (s = 7.5) and the whole box, not after 100
  // %.
  f = firstSeen(scene.w, flight(), fpv);
  ASSERT_TRUE(f[0].distance);
  const double s_90 = 5.0 + *f[0].time;
  EXPECT_GT(s_90, 7.5);
  EXPECT_LE(s_90, s_all);
  EXPECT_NEAR(*f[0].distance, distanceToHidden(s_90), 1e-9);

  // Before s = 7.5 no ray reaches it first; half-way it is partly visible.
  const auto at = [&](double s) {
    Eigen::Isometry3d body = Eigen::Isometry3d::Identity();
    body.translation() = Vector3d(s, 0, 1);
    return visibleFraction(scene.w, scene.hidden, body * fpv.body_from_camera, fpv, 12);
  };
  EXPECT_DOUBLE_EQ(*at(7.4), 0.0);
  EXPECT_GT(*at(8.3), 0.0);
  EXPECT_LT(*at(8.3), 0.9);
  EXPECT_DOUBLE_EQ(*at(9.2), 1.0);
  // firstSeen (which stops counting early) agrees with the fraction view by view.
  double s_scan = -1;
  for (const FpvView& v : flight())
    if (const auto frac = at(v.t); frac && *frac >= 0.9) {
      s_scan = v.t;
      break;
    }
  EXPECT_DOUBLE_EQ(s_scan, s_90);
}

TEST(MetricsFirstSeen, LookingTheOtherWaySeesNothing) {
  const WallScene scene;
  const std::vector<FirstSeen> f =
      firstSeen(scene.w, flight(std::numbers::pi), geometry::CameraModel{});
  for (const FirstSeen& x : f) EXPECT_FALSE(x.distance) << x.id;
  EXPECT_TRUE(firstSeen(scene.w, {}, geometry::CameraModel{}).at(0).id == "hidden");
}

TEST(MetricsFirstSeen, ATallPillarNeedsOnlyItsPartAtTheDronesHeightInView) {
  // A 3 m tall 0.6 m pillar, its front face 2.2 m ahead of a camera at 1 m: its top (2 m above
  // the camera, 42 degrees up) never fits the image (32 degrees up), its part within +-0.5 m of
  // the camera's height does (13 degrees).
  World w = emptyWorld();
  w.add(prim("pillar", sim::Box{Vector3d(7.5, 0, 1.5), Vector3d(0.6, 0.6, 3.0), 0.0}, true));
  std::vector<FpvView> views(1);
  views[0].pose.position = Vector3d(5.0, 0, 1);
  MetricsConfig whole;
  whole.visibility_band = 0.0;
  EXPECT_FALSE(firstSeen(w, views, geometry::CameraModel{}, whole).at(0).distance);
  const std::vector<FirstSeen> f = firstSeen(w, views, geometry::CameraModel{});
  ASSERT_TRUE(f.at(0).distance);
  EXPECT_NEAR(*f[0].distance, 2.2, 1e-9);
  MetricsConfig bad;
  bad.visibility_band = -1.0;
  EXPECT_EQ(validate(bad), "visibility_band: must not be negative");
}

// ---- Everything together
// ------------------------------------------------------------------------------------

TEST(MetricsTrial, ComputeMetricsGathersTheParts) {
  sim::Scenario sc;
  sc.world = emptyWorld();
  sc.world.addFloor();
  const int r1 = sc.world.add(prim("r1", ring(Vector3d(5, 0, 1))));
  const int r2 =
      sc.world.add(prim("r2", ring(Vector3d(10, 1.0, 1))));  // flown 1 m off centre: a miss
  sc.world.add(prim("surprise", sim::Box{Vector3d(16, 0, 1), Vector3d(0.4, 0.4, 0.4), 0.0}, true));
  sc.course = {r1, r2};
  sc.task.goal = sim::Goal{Vector3d(13, 0, 1), 0.495};

  Trace tr;
  tr.samples = line(Vector3d(0, 0, 1), Vector3d(14, 0, 1), 1.5, 3.0);
  for (int k = 0; k < 20; ++k)
    tr.samples[static_cast<std::size_t>(k)].velocity *= 0.5 * k / 20.0;  // from rest
  tr.plans = {plan(0, {Vector3d(0, 0, 1), Vector3d(6, 0, 1)}),
              plan(0, {Vector3d(0, 0, 1), Vector3d(5, 2, 1), Vector3d(6, 0, 1)}),
              plan(1, {Vector3d(6, 0, 1), Vector3d(10, 1, 1), Vector3d(11, 1, 1)})};
  for (std::size_t k = 0; k < tr.samples.size(); k += 3) {
    FpvView v;
    v.t = tr.samples[k].t;
    v.pose.position = tr.samples[k].position;
    tr.views.push_back(v);
  }
  const geometry::CameraModel fpv;
  const TrialMetrics m = computeMetrics(sc, tr, fpv);
  EXPECT_EQ(m.total, 2);
  EXPECT_EQ(m.resolved, 2);
  EXPECT_EQ(m.passed, 1);
  EXPECT_DOUBLE_EQ(*m.success_rate, 0.5);
  EXPECT_NEAR(*m.finish_time_s, (13 - 0.495) / 1.5, 0.011);  // the first tick within the radius
  EXPECT_EQ(m.switches, 1);
  EXPECT_EQ(m.switches_per_element, (std::vector<int>{1, 0}));
  EXPECT_DOUBLE_EQ(*m.topological_stability, 2.0);
  EXPECT_EQ(m.collisions, 0);
  // Beside r2's tube (major radius 0.55, minor 0.05), the nearest tick within 7.5 mm of x = 10.
  EXPECT_NEAR(*m.min_clearance_m, 1.0 - 0.55 - 0.05 - 0.2, 1e-4);
  EXPECT_EQ(m.min_clearance_id, "r2");
  EXPECT_NEAR(*m.mean_speed, 1.5, 1e-12);
  EXPECT_NEAR(*m.speed_std, 0.0, 1e-12);
  EXPECT_NEAR(*m.mean_desired_speed, 1.5, 1e-12);
  EXPECT_NEAR(m.max_speed, 1.5, 1e-12);
  ASSERT_EQ(m.first_seen_m.size(), 1u);
  EXPECT_EQ(m.first_seen_ids, std::vector<std::string>{"surprise"});
  ASSERT_TRUE(m.first_seen_m[0]);  // in plain view from the start, 16 - 0.2 m away
  EXPECT_NEAR(*m.first_seen_m[0], 15.8, 1e-9);
}
