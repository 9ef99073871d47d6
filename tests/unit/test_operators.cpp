// The simulated operators: what they mean to do (course following), where they look (the gap
// they mean to take, checked against the geometry of the gap), and what their eye, thumb and
// sticks put out (rates, blink and noise statistics, saccade latency, the throttle's speed, the
// RC pilot's lagging direction), all seeded.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hardware/sim/operators.hpp"
#include "hardware/sim/sim_vehicle.hpp"
#include "planner/intent/rc_intent.hpp"

namespace gpa::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Primitive ring(const std::string& id, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
               double inner = 0.5) {
  Primitive p;
  p.id = id;
  p.shape = Ring{centre, normal.normalized(), inner, 0.1};
  return p;
}

Primitive box(const std::string& id, const Eigen::Vector3d& centre, const Eigen::Vector3d& size) {
  Primitive p;
  p.id = id;
  p.shape = Box{centre, size, 0.0};
  return p;
}

// Two rings along +x, then a goal; the drone starts at the origin at 1 m.
Scenario twoRings() {
  Scenario s;
  s.name = "two rings";
  s.world = World(Aabb{Eigen::Vector3d(-5, -10, 0), Eigen::Vector3d(30, 10, 4)});
  s.world.addFloor();
  s.course.push_back(s.world.add(ring("r1", {5, 0, 1}, {1, 0, 0})));
  s.course.push_back(s.world.add(ring("r2", {10, 2, 1.5}, {1, 0.4, 0})));
  s.start.position = {0, 0, 1};
  s.task.goal = Goal{{15, 2, 1}, 1.0};
  return s;
}

TEST(CourseFollower, TakesTheCourseInOrderThenTheGoal) {
  const Scenario s = twoRings();
  CourseFollower f(s, {});
  ASSERT_EQ(f.aims().size(), 3u);
  EXPECT_EQ(f.aims()[0].element, 0);
  EXPECT_EQ(f.aims()[1].element, 1);
  EXPECT_TRUE(f.aims()[2].goal);
  EXPECT_EQ(f.nextElement(), 0);
  // Crossing ring 2's plane first counts for nothing, and so does crossing ring 1's plane far away
  // or backwards.
  EXPECT_FALSE(f.update({9.8, 2, 1.5}, {10.2, 2, 1.5}));
  EXPECT_FALSE(f.update({4.9, 8, 1}, {5.1, 8, 1}));
  EXPECT_FALSE(f.update({5.1, 0, 1}, {4.9, 0, 1}));
  EXPECT_EQ(f.index(), 0u);
  // Through ring 1, forwards; a miss beside ring 2 (1 m off its centre, within the pass radius)
  // also moves the operator on.
  EXPECT_TRUE(f.update({4.9, 0, 1}, {5.1, 0, 1}));
  EXPECT_EQ(f.nextElement(), 1);
  const Eigen::Vector3d n = Eigen::Vector3d(1, 0.4, 0).normalized(), in_plane(-n.y(), n.x(), 0.0);
  const Eigen::Vector3d beside = Eigen::Vector3d(10, 2, 1.5) + 1.0 * in_plane;
  EXPECT_TRUE(f.update(beside - 0.2 * n, beside + 0.2 * n));
  EXPECT_EQ(f.nextElement(), -1);
  EXPECT_FALSE(f.done());
  EXPECT_FALSE(f.update({13, 2, 1}, {13.9, 2, 1}));  // 1.1 m from the goal
  EXPECT_TRUE(f.update({13.9, 2, 1}, {14.1, 2, 1}));
  EXPECT_TRUE(f.done());
}

TEST(CourseFollower, FollowsARouteAndPassesItsPoints) {
  Scenario s = twoRings();
  s.task.route = {
      {0, 0, 1}, {5, 0, 1}, {8, -3, 1}, {15, 2, 1}};  // the start, ring 1, a corner, the goal
  CourseFollower f(s, {});
  ASSERT_EQ(f.aims().size(), 3u);  // the start dropped, the last point is the goal
  EXPECT_EQ(f.aims()[0].element, 0);
  EXPECT_EQ(f.aims()[1].element, -1);
  EXPECT_TRUE(f.aims()[2].goal);
  f.update({4.9, 0, 1}, {5.1, 0, 1});
  ASSERT_EQ(f.index(), 1u);
  // The corner (8, -3) is passed 1.5 m wide of it: beyond the 1 m reach, but over the plane
  // normal to the leg from ring 1.
  const Eigen::Vector3d leg = Eigen::Vector3d(3, -3, 0).normalized();
  const Eigen::Vector3d side(leg.y(), -leg.x(), 0.0);
  const Eigen::Vector3d p = Eigen::Vector3d(8, -3, 1) + 1.5 * side;
  EXPECT_FALSE(f.update(p - 0.2 * leg, p - 0.1 * leg));
  EXPECT_TRUE(f.update(p - 0.1 * leg, p + 0.1 * leg));
  EXPECT_EQ(f.index(), 2u);
}

// A wall across the way at x = 4 with a 1 m gap for y in [1, 2]; the aim straight behind it.
TEST(ChooseLook, LooksThroughTheNearestGapWideEnoughForTheProbe) {
  World w(Aabb{Eigen::Vector3d(-5, -10, 0), Eigen::Vector3d(20, 10, 4)});
  w.add(box("left", {4, 6, 1.5}, {0.2, 8, 3}));       // y in [2, 10]
  w.add(box("right", {4, -4.5, 1.5}, {0.2, 11, 3}));  // y in [-10, 1]
  Aim aim;
  aim.point = {8, 0, 1};
  const Eigen::Vector3d eye(0, 0, 1);
  OperatorConfig c;
  const Eigen::Vector3d look = chooseLook(w, aim, eye, std::nullopt, c);
  const Eigen::Vector3d d = (look - eye).normalized();
  // The probe's outer rays stand 0.35 m to either side (normal to d): the direction's lateral
  // position at the wall's face (x = 3.9) must keep 0.35 / cos(yaw) from the gap's edges.
  const double yaw = std::atan2(d.y(), d.x());
  const double y_at_wall = 3.9 * std::tan(yaw), half = 0.35 / std::cos(yaw);
  EXPECT_GE(y_at_wall - half, 1.0 - 1e-6) << "yaw " << yaw / kDeg;
  EXPECT_LE(y_at_wall + half, 2.0 + 1e-6);
  // and it is the nearest such direction to the aim on the 2-degree search grid: 2 degrees less
  // would not clear the gap's near edge.
  const double less = yaw - 2.0 * kDeg;
  EXPECT_LT(4.1 * std::tan(less) - 0.35 / std::cos(less), 1.0);
  EXPECT_NEAR(d.z(), 0.0, 1e-9);
  EXPECT_NEAR((look - eye).norm(), c.look_distance, 1e-9);
  // A course element: its opening's centre, whatever stands around.
  Aim element;
  element.element = 0;
  element.point = {4, 1.5, 1};
  EXPECT_EQ(chooseLook(w, element, eye, std::nullopt, c), element.point);
  // Committed to a gap: kept while it is free, even with another free direction as near.
  const std::optional<Eigen::Vector3d> previous = d;
  EXPECT_LT((chooseLook(w, aim, eye, previous, c) - look).norm(), 1e-9);
}

struct EyeRun {
  std::vector<intent::GazeSample> samples;
};

EyeRun watch(SimOperator& person, double from, double until) {
  EyeRun r;
  for (int k = static_cast<int>(std::lround(from * 100));
       k <= static_cast<int>(std::lround(until * 100)); ++k) {
    const std::vector<intent::GazeSample> s = person.gaze().poll(k * 0.01);
    r.samples.insert(r.samples.end(), s.begin(), s.end());
  }
  return r;
}

TEST(GazeOperator, FixatesTheRingWithTheBudgetsErrorAndBlinksFifteenTimesAMinute) {
  const Scenario s = twoRings();
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  const geometry::CameraModel fpv;
  OperatorConfig c;
  c.glance_interval_s = 1e9;  // no glances here: they are tested below
  c.budget.give_up_s = 1e9;   // hovering: it would give the ring up
  SimOperator person(s, vehicle, fpv, OperatorKind::kGaze, 42, c);
  const EyeRun run = watch(person, 0.0, 120.5);
  // 120 Hz from the start time on.
  EXPECT_NEAR(static_cast<double>(run.samples.size()), 120.0 * 120.0, 2.0);
  EXPECT_GE(run.samples.front().t, c.start_time - 1e-9);
  // Ring 1's centre as the camera sees it (hovering, facing it): the image centre, 1 m up.
  Eigen::Vector2d truth;
  ASSERT_TRUE(fpv.project(
      (vehicle.state().attitude.toRotationMatrix() * fpv.body_from_camera.linear()).transpose() *
          (Eigen::Vector3d(5, 0, 1) -
           (vehicle.state().position + fpv.body_from_camera.translation())),
      truth));
  int low = 0;
  double sum_x = 0, sum_y = 0, sq_x = 0, sq_y = 0;
  int n = 0;
  for (const intent::GazeSample& g : run.samples) {
    if (g.confidence < 0.6) {
      ++low;
      continue;
    }
    const Eigen::Vector2d e = g.pixel - truth;
    sum_x += e.x();
    sum_y += e.y();
    sq_x += e.x() * e.x();
    sq_y += e.y() * e.y();
    ++n;
  }
  // The budget's bias and jitter together (the bias wanders with 0.8 s: some 75 independent
  // values in two minutes, hence the margins).
  const double sigma =
      fpv.intrinsics.fx *
      std::tan(std::hypot(c.budget.direction_bias_deg, c.budget.direction_jitter_deg) * kDeg);
  EXPECT_NEAR(std::sqrt(sq_x / n), sigma, 0.15 * sigma);
  EXPECT_NEAR(std::sqrt(sq_y / n), sigma, 0.15 * sigma);
  EXPECT_NEAR(sum_x / n, 0.0, 0.25 * sigma);
  EXPECT_NEAR(sum_y / n, 0.0, 0.25 * sigma);
  // Blinks: a Poisson process of 15 a minute (about 30 in two minutes; 4 sigma either side), each
  // 150 ms of low-confidence samples (18 at 120 Hz).
  EXPECT_GE(person.blinks(), 30 - 4 * 5);
  EXPECT_LE(person.blinks(), 30 + 4 * 5);
  EXPECT_NEAR(static_cast<double>(low) / person.blinks(), 18.0, 1.0);
  EXPECT_EQ(person.glances(), 0);
}

TEST(GazeOperator, GlancesAwayOccasionallyAndBriefly) {
  Scenario s = twoRings();
  s.world = World(Aabb{Eigen::Vector3d(-5, -10, 0), Eigen::Vector3d(60, 10, 4)});
  s.course = {s.world.add(ring("far", {50, 0, 1}, {1, 0, 0}))};  // farther than the quiet distance
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  OperatorConfig c;
  c.blinks_per_minute = 0.0;
  c.budget.give_up_s = 1e9;  // hovering: it would give the ring up
  SimOperator person(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 3, c);
  const EyeRun run = watch(person, 0.0, 240.0);
  // About every 8 s: some 30 in four minutes.
  EXPECT_GE(person.glances(), 30 - 4 * 6);
  EXPECT_LE(person.glances(), 30 + 4 * 6);
  // Each one 0.1-0.2 s, 10-20 degrees away from the fixation (noise aside).
  const double f = geometry::CameraModel{}.intrinsics.fx;
  int away = 0;
  for (const intent::GazeSample& g : run.samples)
    away += (g.pixel - Eigen::Vector2d(319.5, 239.5)).norm() > f * std::tan(7.0 * kDeg);
  EXPECT_GE(away, person.glances() * 12 - 10);  // at least 0.1 s of samples each
  EXPECT_LE(away, person.glances() * 25 + 10);  // at most 0.2 s each
}

TEST(GazeOperator, LooksAtTheNextRingAfterASaccadeLatency) {
  const Scenario s = twoRings();
  SimVehicle vehicle;
  vehicle.reset({4.8, 0, 1}, 0.0);
  OperatorConfig c;
  c.blinks_per_minute = 0.0;
  c.glance_interval_s = 1e9;
  c.budget.direction_bias_deg = c.budget.direction_jitter_deg = 0.0;
  const geometry::CameraModel fpv;
  SimOperator person(s, vehicle, fpv, OperatorKind::kGaze, 9, c);
  watch(person, 0.0, 1.0);
  EXPECT_EQ(person.follower().nextElement(), 0);
  // Through ring 1 (the vehicle put just beyond it): ring 2 becomes the aim at t = 1.01.
  vehicle.reset({5.2, 0, 1}, 0.0, 1.0);
  const EyeRun run = watch(person, 1.01, 2.0);
  EXPECT_EQ(person.follower().nextElement(), 1);
  // The look at ring 2, and at most one catch-up saccade before it: ring 1, the old fixation,
  // jumped to the image's edge when the vehicle was put beyond it.
  EXPECT_GE(person.saccades(), 1);
  EXPECT_LE(person.saccades(), 2);
  // Ring 2's centre in the image from the new pose.
  const Eigen::Vector3d eye = vehicle.state().position + fpv.body_from_camera.translation();
  Eigen::Vector2d ring2;
  ASSERT_TRUE(fpv.project(
      fpv.body_from_camera.linear().transpose() * (Eigen::Vector3d(10, 2, 1.5) - eye), ring2));
  double arrived = -1;
  for (const intent::GazeSample& g : run.samples) {
    if ((g.pixel - ring2).norm() < 1.0) {
      arrived = g.t;
      break;
    }
  }
  ASSERT_GT(arrived, 0.0);
  // The reaction (0.22 s, within 0.05 s either way), then the 40 ms saccade.
  EXPECT_GE(arrived - 1.01, c.budget.reaction_s - 0.05 + 0.04 - 0.02);
  EXPECT_LE(arrived - 1.01, c.budget.reaction_s + 0.05 + 0.04 + 0.02);
}

TEST(GazeOperator, LooksAtTheImageEdgeTowardsATargetOutOfView) {
  Scenario s = twoRings();
  s.course = {s.world.add(ring("behind_left", {0, 5, 1}, {0, 1, 0}))};
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  OperatorConfig c;
  c.blinks_per_minute = 0.0;
  c.glance_interval_s = 1e9;
  c.budget.direction_bias_deg = c.budget.direction_jitter_deg = 0.0;
  const geometry::CameraModel fpv;
  SimOperator person(s, vehicle, fpv, OperatorKind::kGaze, 1, c);
  const EyeRun run = watch(person, 0.0, 1.0);
  ASSERT_FALSE(run.samples.empty());
  // 90 degrees to the left: on the left edge band (5 % in), at the horizon row.
  EXPECT_NEAR(run.samples.back().pixel.x(), 319.5 - 0.9 * 320.0, 1.0);
  EXPECT_NEAR(run.samples.back().pixel.y(), 239.5, 3.0);
}

TEST(Throttle, AsksForTheDesiredSpeedAfterARampAndLetsGoAtTheEnd) {
  Scenario s = twoRings();
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  OperatorConfig c;
  c.desired_speed = 1.2;
  SimOperator person(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 5, c);
  std::vector<link::ThrottleSample> samples;
  for (int k = 0; k <= 300; ++k) {
    if (auto t = person.throttle().poll(k * 0.01)) samples.push_back(*t);
  }
  EXPECT_NEAR(static_cast<double>(samples.size()), 50.0 * 2.5, 2.0);  // 50 Hz from 0.5 s
  EXPECT_NEAR(samples.front().t, c.start_time, 1e-9);
  EXPECT_LT(intent::desiredSpeed(samples.front().value, c.throttle), 0.05);
  double sum = 0;
  int n = 0;
  for (const link::ThrottleSample& t : samples) {
    if (t.t < c.start_time + c.throttle_ramp_s + 0.01) continue;
    const double v = intent::desiredSpeed(t.value, c.throttle);
    EXPECT_NEAR(v, 1.2, 0.05);
    sum += v;
    ++n;
  }
  EXPECT_NEAR(sum / n, 1.2, 0.005);
  // Through both rings and at the goal: the thumb lets go.
  vehicle.reset({5.2, 0, 1}, 0.0, 3.0);
  person.throttle().poll(3.01);
  vehicle.reset({10.2, 2, 1.5}, 0.0, 3.02);
  person.throttle().poll(3.03);
  vehicle.reset({15, 2, 1}, 0.0, 3.04);
  person.throttle().poll(3.05);
  ASSERT_TRUE(person.done());
  const auto last = person.throttle().poll(3.1);
  ASSERT_TRUE(last.has_value());
  EXPECT_EQ(last->value, 0.0);
}

TEST(RcOperator, StickDirectionFollowsTheLookAfterTheReactionDelayAndLag) {
  Scenario s = twoRings();
  s.course = {s.world.add(ring("ahead", {5, 0, 1}, {1, 0, 0})),
              s.world.add(ring("left", {5.2, 5, 1}, {0, 1, 0}))};
  SimVehicle vehicle;
  vehicle.reset({4.8, 0, 1}, 0.0);
  OperatorConfig c;
  SimOperator person(s, vehicle, geometry::CameraModel{}, OperatorKind::kRc, 11, c);
  geometry::Pose pose;
  pose.position = {4.8, 0, 1};
  auto angleTo = [&](const intent::RcSticks& st, const Eigen::Vector3d& want) {
    const std::optional<Eigen::Vector3d> d = intent::rcDirection(st, pose);
    return d ? std::acos(std::clamp(d->dot(want), -1.0, 1.0)) : 1e9;
  };
  // The thumbs start on the first look: ring "ahead", straight on (pitch forward).
  int n = 0;
  for (int k = 0; k <= 150; ++k) {
    if (auto st = person.sticks().poll(k * 0.01)) {
      ++n;
      EXPECT_LT(angleTo(*st, Eigen::Vector3d::UnitX()), 15.0 * kDeg) << "t " << k * 0.01;
    }
  }
  EXPECT_NEAR(n, 50, 1);  // 50 Hz from 0.5 s
  // Through it (the vehicle put beyond it at t = 1.5): the look turns 90 degrees left at 1.51.
  vehicle.reset({5.2, 0, 1}, 0.0, 1.5);
  pose.position = {5.2, 0, 1};
  const double change = 1.51;
  for (int k = 151; k <= 400; ++k) {
    const double t = k * 0.01;
    const auto st = person.sticks().poll(t);
    if (!st) continue;
    if (t < change + c.budget.reaction_s - 0.02) {
      // not reacted yet: still straight on
      EXPECT_LT(angleTo(*st, Eigen::Vector3d::UnitX()), 15.0 * kDeg)
          << "moved before reacting, t " << t;
    }
    if (t > change + c.budget.reaction_s + 4.0 * c.budget.lag_s) {
      // The intended direction (0, 1, 0) within the budget's error (1.4 degrees, 1 sigma per
      // axis: well within 20 degrees).
      EXPECT_LT(angleTo(*st, Eigen::Vector3d::UnitY()), 20.0 * kDeg) << "t " << t;
    }
  }
}

// A vehicle that is where the test puts it, at the velocity it is given.
struct PlacedVehicle final : link::Vehicle {
  link::VehicleState s;
  link::VehicleState state() const override { return s; }
  void command(const link::TrajectorySetpoint&) override {}
};

// Both kinds hover facing a ring straight ahead for ten minutes; the direction each gives (the
// eye's point on the image, the sticks' direction) errs by the budget's bias and jitter together,
// in degrees, per axis, and wanders with the bias's correlation time.
TEST(Operators, BothKindsShareTheDirectionErrorBudget) {
  const Scenario s = twoRings();  // ring 1 at (5, 0, 1), straight ahead of the start
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  const geometry::CameraModel fpv;
  OperatorConfig c;
  c.blinks_per_minute = 0.0;
  c.glance_interval_s = 1e9;
  c.budget.give_up_s = 1e9;  // hovering: it would give the ring up
  const double budget_deg = std::hypot(c.budget.direction_bias_deg, c.budget.direction_jitter_deg);
  // Per axis: the RMS error (degrees) and the correlation of errors 0.1 s apart.
  struct Spread {
    double rms[2];
    double correlation[2];
  };
  auto spread = [](const std::vector<Eigen::Vector2d>& e, int lag) {
    Spread out{};
    for (int k = 0; k < 2; ++k) {
      double sq = 0, co = 0;
      for (std::size_t i = 0; i < e.size(); ++i) {
        sq += e[i][k] * e[i][k];
        if (i >= static_cast<std::size_t>(lag)) co += e[i][k] * e[i - lag][k];
      }
      out.rms[k] = std::sqrt(sq / e.size());
      out.correlation[k] = co / (e.size() - lag) / (sq / e.size());
    }
    return out;
  };
  // The eye: the angle at the camera between the sample and the ring's centre.
  SimOperator eye(s, vehicle, fpv, OperatorKind::kGaze, 21, c);
  Eigen::Vector2d truth;
  ASSERT_TRUE(fpv.project(fpv.body_from_camera.linear().transpose() *
                              (Eigen::Vector3d(5, 0, 1) -
                               (vehicle.state().position + fpv.body_from_camera.translation())),
                          truth));
  std::vector<Eigen::Vector2d> eye_errors;
  for (const intent::GazeSample& g : watch(eye, 0.0, 600.0).samples) {
    const Eigen::Vector2d e = g.pixel - truth;
    eye_errors.emplace_back(std::atan(e.x() / fpv.intrinsics.fx) / kDeg,
                            std::atan(e.y() / fpv.intrinsics.fy) / kDeg);
  }
  // The thumb: the sticks' direction against straight ahead (pitch full), sideways and up.
  SimOperator thumb(s, vehicle, fpv, OperatorKind::kRc, 21, c);
  std::vector<Eigen::Vector2d> stick_errors;
  for (int k = 0; k <= 60000; ++k) {
    if (const auto st = thumb.sticks().poll(k * 0.01)) {
      const Eigen::Vector3d d = *intent::rcDirection(*st, 0.0);
      stick_errors.emplace_back(std::atan2(d.y(), d.x()) / kDeg,
                                std::atan2(d.z(), std::hypot(d.x(), d.y())) / kDeg);
    }
  }
  ASSERT_GT(eye_errors.size(), 70000u);
  ASSERT_GT(stick_errors.size(), 29000u);
  const Spread es = spread(eye_errors, 12), ss = spread(stick_errors, 5);  // 0.1 s apart
  // Bias and jitter of equal size: half the variance stays correlated over 0.1 s (exp(-0.1/0.8)).
  const double correlation = 0.5 * std::exp(-0.1 / c.budget.direction_bias_s);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(es.rms[k], budget_deg, 0.1 * budget_deg) << "eye, axis " << k;
    EXPECT_NEAR(ss.rms[k], budget_deg, 0.1 * budget_deg) << "sticks, axis " << k;
    EXPECT_NEAR(es.correlation[k], correlation, 0.08) << "eye, axis " << k;
    EXPECT_NEAR(ss.correlation[k], correlation, 0.08) << "sticks, axis " << k;
  }
}

// A route with a corner at (10, 0, 1), then (10, 10, 1): flying at 1.5 m/s, the operator is done
// with the corner 2.25 m (lead_s = 1.5 s) before it and looks into the next leg; hovering, not.
TEST(Operators, GazeLeadsIntoTheNextLegBeforeACorner) {
  Scenario s;
  s.world = World(Aabb{Eigen::Vector3d(-5, -10, 0), Eigen::Vector3d(30, 20, 4)});
  s.world.addFloor();
  s.start.position = {0, 0, 1};
  s.task.route = {{0, 0, 1}, {10, 0, 1}, {10, 10, 1}};
  s.task.goal = Goal{{10, 10, 1}, 1.0};
  OperatorConfig c;
  for (const OperatorKind kind : {OperatorKind::kGaze, OperatorKind::kRc}) {
    PlacedVehicle vehicle;
    vehicle.s.position = {0, 0, 1};
    SimOperator person(s, vehicle, geometry::CameraModel{}, kind, 4, c);
    auto at = [&](const Eigen::Vector3d& p, double speed, double t) {
      vehicle.s.position = p;
      vehicle.s.velocity = {speed, 0, 0};
      person.throttle().poll(t);
    };
    at({1, 0, 1}, 1.5, 1.0);
    at({7.6, 0, 1}, 0.0, 2.0);  // 2.4 m from the corner, hovering: no lead
    at({7.8, 0, 1}, 0.0, 3.0);
    EXPECT_EQ(person.follower().index(), 0u);
    EXPECT_EQ(person.leads(), 0);
    at({7.6, 0, 1}, 1.5, 4.0);  // 2.4 m away at 1.5 m/s: 1.6 s
    EXPECT_EQ(person.follower().index(), 0u);
    const Eigen::Vector3d before = *person.lookPoint();
    EXPECT_LT(std::abs(std::atan2(before.y(), before.x() - 7.6)), 1e-6);  // along the corridor
    at({7.8, 0, 1}, 1.5, 4.1);                                            // 2.2 m away: 1.47 s
    EXPECT_EQ(person.follower().index(), 1u);
    EXPECT_EQ(person.leads(), 1);
    // The look now goes to the next route point (free space: straight at it).
    const Eigen::Vector3d look = *person.lookPoint();
    EXPECT_NEAR(std::atan2(look.y(), look.x() - 7.8), std::atan2(10.0, 2.2), 0.02);
  }
}

// Hovering short of a ring that it cannot reach (the drone makes no headway), the operator gives
// the ring up after give_up_s and aims at the next one; both kinds alike.
TEST(Operators, GiveUpOnARingWithoutHeadwayAfterTheBudgetsTime) {
  const Scenario s = twoRings();
  OperatorConfig c;
  for (const OperatorKind kind : {OperatorKind::kGaze, OperatorKind::kRc}) {
    PlacedVehicle vehicle;
    vehicle.s.position = {2, 0, 1};
    SimOperator person(s, vehicle, geometry::CameraModel{}, kind, 6, c);
    // Headway is counted from the end of the throttle's ramp (0.5 + 1.0 s).
    const double give_up = c.start_time + c.throttle_ramp_s + c.budget.give_up_s;
    for (int k = 0; k * 0.01 < give_up - 0.05; ++k) person.throttle().poll(k * 0.01);
    EXPECT_EQ(person.follower().nextElement(), 0);
    EXPECT_EQ(person.givenUp(), 0);
    person.throttle().poll(give_up + 0.05);
    EXPECT_EQ(person.follower().nextElement(), 1) << toString(kind);
    EXPECT_EQ(person.givenUp(), 1);
  }
}

TEST(Operators, AreDeterministicForASeed) {
  const Scenario s = twoRings();
  SimVehicle vehicle;
  vehicle.reset(s.start.position, 0.0);
  SimOperator a(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 77);
  SimOperator b(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 77);
  SimOperator other(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 78);
  const EyeRun ra = watch(a, 0.0, 20.0), rb = watch(b, 0.0, 20.0), ro = watch(other, 0.0, 20.0);
  ASSERT_EQ(ra.samples.size(), rb.samples.size());
  int differ = 0;
  for (std::size_t i = 0; i < ra.samples.size(); ++i) {
    EXPECT_EQ(ra.samples[i].pixel, rb.samples[i].pixel);
    EXPECT_EQ(ra.samples[i].confidence, rb.samples[i].confidence);
    differ += i < ro.samples.size() && ro.samples[i].pixel != ra.samples[i].pixel;
  }
  EXPECT_GT(differ, static_cast<int>(ra.samples.size()) / 2);
}

TEST(Operators, RejectBadSettingsNamingThem) {
  EXPECT_EQ(validate(OperatorConfig{}), "");
  OperatorConfig c;
  c.gaze_rate = 0.0;
  EXPECT_EQ(validate(c), "gaze_rate: must be positive");
  c = {};
  c.budget.direction_jitter_deg = std::nan("");
  EXPECT_EQ(validate(c), "budget.direction_jitter_deg: must not be negative");
  c = {};
  c.budget.lag_s = 0.0;
  EXPECT_EQ(validate(c), "budget.lag_s: must be positive");
  c = {};
  c.desired_speed = 2.5;
  EXPECT_NE(validate(c).find("desired_speed: 2.5"), std::string::npos) << validate(c);
  EXPECT_THROW(operatorKindFromString("joystick"), std::invalid_argument);
  try {
    operatorKindFromString("joystick");
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown operator \"joystick\" (expected gaze or rc)");
  }
  const Scenario s = twoRings();
  SimVehicle vehicle;
  c = {};
  c.fixation_max_s = 0.1;
  EXPECT_THROW(SimOperator(s, vehicle, geometry::CameraModel{}, OperatorKind::kGaze, 1, c),
               std::invalid_argument);
}

}  // namespace
}  // namespace gpa::sim
