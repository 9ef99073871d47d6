// The onboard runtime in closed loop with the simulated vehicle: a depth camera ray-casting the
// true world at 30 Hz from the vehicle's true pose, an operator who fixates a point beyond the gap
// between two pillars (120 Hz, ~1 degree of noise), and a throttle. The drone flies through the
// gap without touching the true pillars, near the desired speed; when the throttle or the gaze
// goes stale it brakes and hovers, and says why.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "common/depth_raycast.hpp"
#include "common/intent_scenes.hpp"
#include "hardware/sim/sim_vehicle.hpp"
#include "server/onboard/runtime/runtime.hpp"

namespace gpa::runtime {
namespace {

class TruthDepthCamera final : public link::DepthCamera {
 public:
  TruthDepthCamera(const traj::AnalyticDistanceField& world, const sim::SimVehicle& vehicle)
      : world_(world), vehicle_(vehicle) {}
  const geometry::CameraModel& model() const override { return camera_; }
  std::optional<link::DepthFrame> poll(double now) override {
    if (now + 1e-9 < next_) return std::nullopt;
    next_ += 1.0 / 30.0;
    link::DepthFrame f;
    f.t = now;
    const link::VehicleState s = vehicle_.state();
    f.pose.position = s.position;
    f.pose.orientation = s.attitude;
    f.image = test::renderDepth(world_, camera_, f.pose, 10.0);
    return f;
  }

 private:
  const traj::AnalyticDistanceField& world_;
  const sim::SimVehicle& vehicle_;
  geometry::CameraModel camera_;
  double next_ = 0.0;
};

// An operator who fixates one world point: 120 Hz samples of its FPV pixel seen from the
// vehicle's true pose, with ~1 degree of noise; confidence drops to 0 (a long blink) from
// `blink_from` on.
class FixatingOperator final : public link::GazeSource {
 public:
  FixatingOperator(const sim::SimVehicle& vehicle, Eigen::Vector3d target, double blink_from = 1e9)
      : vehicle_(vehicle), target_(std::move(target)), blink_from_(blink_from) {}
  std::vector<intent::GazeSample> poll(double now) override {
    std::vector<intent::GazeSample> out;
    while (next_ <= now + 1e-9) {
      const link::VehicleState s = vehicle_.state();
      geometry::Pose pose;
      pose.position = s.position;
      pose.orientation = s.attitude;
      Eigen::Vector2d px;
      const Eigen::Vector3d q =
          (pose.worldFromBody() * camera_.body_from_camera).inverse() * target_;
      if (camera_.project(q, px)) {
        out.push_back({next_, px + Eigen::Vector2d(noise_(rng_), noise_(rng_)),
                       next_ >= blink_from_ ? 0.0 : 0.95});
      }
      next_ += 1.0 / 120.0;
    }
    return out;
  }

 private:
  const sim::SimVehicle& vehicle_;
  Eigen::Vector3d target_;
  double blink_from_;
  geometry::CameraModel camera_;
  std::mt19937 rng_{7};
  std::normal_distribution<double> noise_{0.0, 6.8};  // ~1 degree at 387 px focal length
  double next_ = 0.0;
};

class Throttle final : public link::ThrottleSource {
 public:
  explicit Throttle(double value, double until = 1e9) : value_(value), until_(until) {}
  void set(double value) { value_ = value; }
  std::optional<link::ThrottleSample> poll(double now) override {
    if (now > until_) return std::nullopt;  // the radio link is gone
    return link::ThrottleSample{now, value_};
  }

 private:
  double value_, until_;
};

struct Flight {
  double min_clearance = 1e9;
  double max_x = -1e9;
  double speed_sum = 0.0;
  int speed_samples = 0;
};

// Ticks the loop at 100 Hz over [from, until] (the vehicle first, then the runtime).
Flight fly(Runtime& runtime, sim::SimVehicle& vehicle, const traj::AnalyticDistanceField& world,
           double from, double until, double cruise_from_x = 1.0, double cruise_to_x = 4.0) {
  Flight f;
  for (int k = static_cast<int>(std::lround(from * 100.0));
       k <= static_cast<int>(std::lround(until * 100.0)); ++k) {
    const double t = k * 0.01;
    vehicle.advanceTo(t);
    runtime.tick(t);
    const link::VehicleState s = vehicle.state();
    f.min_clearance = std::min(f.min_clearance, world.evaluate(s.position, 0.0).distance);
    f.max_x = std::max(f.max_x, s.position.x());
    if (s.position.x() > cruise_from_x && s.position.x() < cruise_to_x) {
      f.speed_sum += s.velocity.norm();
      ++f.speed_samples;
    }
  }
  return f;
}

traj::AnalyticDistanceField pillarsWithoutFloor() {
  traj::AnalyticDistanceField w;
  w.cylinders.push_back({test::kLeftPillar, test::kPillarRadius, 0.0, 3.0});
  w.cylinders.push_back({test::kRightPillar, test::kPillarRadius, 0.0, 3.0});
  return w;
}

// The controlled stop, against analytic geometry: at 1.5 m/s, a stop at a m/s^2 covers
// v^2 / a = 0.75 m (3), 0.5 m (4.5) or 0.375 m (6), over 2 v / a.
double nearest(const traj::Trajectory& t, const traj::AnalyticDistanceField& w) {
  double d = 1e9;
  for (double tau = 0.0; tau <= t.duration() + 1e-9; tau += 0.005)
    d = std::min(d, w.evaluate(t.position(tau), 0.0).distance);
  return d;
}

TEST(Brake, TakesTheGentlestStopTheMapLeavesClear) {
  link::TrajectorySetpoint s;
  s.position = {0, 0, 1};
  s.velocity = {1.5, 0, 0};
  auto wallAt = [](double x) {
    traj::AnalyticDistanceField w;
    w.boxes.push_back({Eigen::Vector3d(x, -5, -5), Eigen::Vector3d(x + 1, 5, 5)});
    return w;
  };
  for (const auto& [wall, travel] :
       {std::pair{5.0, 0.75}, std::pair{0.9, 0.5}, std::pair{0.3, 0.375}}) {
    const traj::AnalyticDistanceField w = wallAt(wall);
    const traj::Trajectory stop = brakeTrajectory(
        s, {3.0, 4.5, 6.0}, [&](const traj::Trajectory& t) { return nearest(t, w) >= 0.2; });
    EXPECT_NEAR(stop.position(stop.duration()).x(), travel, 1e-9) << "wall at " << wall;
    EXPECT_NEAR(stop.duration(), 2.0 * 1.5 * travel / (1.5 * 1.5), 1e-9);
    EXPECT_LT(stop.velocity(stop.duration()).norm(), 1e-9);
    EXPECT_LT((stop.velocity(0.0) - s.velocity).norm(), 1e-9);
    if (wall > 0.5) {
      EXPECT_GE(nearest(stop, w), 0.2);
    }  // the wall at 0.3 m leaves no stop clear: the hardest
  }
}

TEST(Escape, MovesOutAlongTheGradientToTheWantedClearanceSlowly) {
  traj::AnalyticDistanceField w;
  w.cylinders.push_back({Eigen::Vector2d(1, 0), 0.5, 0.0, 3.0});
  const Eigen::Vector3d p(0.3, 0, 1);  // 0.2 m from the pillar
  const std::optional<traj::Trajectory> way = escapeTrajectory(p, w.evaluate(p, 0.0), 0.4, 0.5);
  ASSERT_TRUE(way.has_value());
  EXPECT_LT((way->position(0.0) - p).norm(), 1e-12);
  EXPECT_NEAR(w.evaluate(way->position(way->duration()), 0.0).distance, 0.4, 1e-9);
  EXPECT_NEAR(way->position(way->duration()).x(), 0.1, 1e-9);  // straight away from the axis
  double previous = 0.0, peak = 0.0;
  for (double tau = 0.0; tau <= way->duration() + 1e-9; tau += 0.01) {
    const double d = w.evaluate(way->position(tau), 0.0).distance;
    EXPECT_GE(d, previous - 1e-12) << "came nearer at " << tau;
    previous = d;
    peak = std::max(peak, way->velocity(tau).norm());
  }
  EXPECT_LE(peak, 0.5 + 1e-9);
  EXPECT_LT(way->velocity(way->duration()).norm(), 1e-9);
  // Nothing to do with the clearance already there, or outside the field.
  EXPECT_FALSE(escapeTrajectory(Eigen::Vector3d(-1, 0, 1),
                                w.evaluate(Eigen::Vector3d(-1, 0, 1), 0.0), 0.4, 0.5));
  traj::DistanceSample outside = w.evaluate(p, 0.0);
  outside.in_domain = false;
  EXPECT_FALSE(escapeTrajectory(p, outside, 0.4, 0.5));
}

TEST(Runtime, AFailedReplanFliesOnOnlyWhileTheTrajectoryAheadIsClearAndFresh) {
  using planner::PlanStatus;
  const RuntimeConfig c;  // plan_deadline_s = 1
  EXPECT_TRUE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kFlying, 0.3, true));
  EXPECT_TRUE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kFlying, 1.0, true));
  EXPECT_FALSE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kFlying, 1.01, true))
      << "past the deadline";
  EXPECT_FALSE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kFlying, 0.3, false))
      << "collision ahead";
  EXPECT_FALSE(fliesOnAfterFailure(c, PlanStatus::kHover, Mode::kFlying, 0.3, true))
      << "the intent says stop";
  EXPECT_FALSE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kBraking, 0.3, true));
  EXPECT_FALSE(fliesOnAfterFailure(c, PlanStatus::kFailed, Mode::kHover, 0.3, true));
  RuntimeConfig strict;
  strict.fly_on_after_failure = false;
  EXPECT_FALSE(fliesOnAfterFailure(strict, PlanStatus::kFailed, Mode::kFlying, 0.3, true));
}

TEST(Runtime, FliesThroughTheGapTheOperatorLooksThrough) {
  const traj::AnalyticDistanceField world = test::twoPillars();
  sim::SimVehicle vehicle;
  vehicle.reset(test::kDronePosition, 0.0);
  TruthDepthCamera depth(world, vehicle);
  FixatingOperator eye(vehicle, {8.0, 0.0, 1.0});
  Throttle throttle(0.55);  // 1.05 m/s
  Runtime runtime({}, vehicle, depth, geometry::CameraModel{}, throttle, &eye);
  const Flight f = fly(runtime, vehicle, world, 0.0, 8.0);
  // the floor counts in the clearance: the drone flies at 1 m, so the pillars bind
  EXPECT_GE(pillarsWithoutFloor().evaluate(vehicle.state().position, 0.0).distance, 0.2);
  EXPECT_GE(f.min_clearance, 0.2) << "the drone (radius 0.2 m) touched the world";
  EXPECT_GT(f.max_x, 4.5) << "it passed the pillars";
  const double desired = 2.0 * (0.55 - 0.05) / 0.95;
  ASSERT_GT(f.speed_samples, 50);
  EXPECT_NEAR(f.speed_sum / f.speed_samples, desired, 0.25 * desired);
  const RuntimeStats& st = runtime.stats();
  std::printf(
      "flight: min clearance %.3f m, mean speed %.2f m/s (desired %.2f), %d replans, %d planned, "
      "%d hovers, %d brakes\n",
      f.min_clearance, f.speed_sum / f.speed_samples, desired, st.replans, st.planned, st.hovers,
      st.brakes);
  if (std::getenv("GPA_RUNTIME_TRACE")) {
    for (const ReplanRecord& r : st.history)
      std::printf("%.2f %s %s\n", r.t, planner::toString(r.status), r.reason.c_str());
  }
  EXPECT_GE(st.depth_frames, 230);
  EXPECT_GT(st.replans, 100);
  EXPECT_EQ(st.failures, 0);
  EXPECT_GT(st.planned, st.replans / 2);
  EXPECT_EQ(st.history.size(), static_cast<std::size_t>(st.replans));
}

// The runtime flying the simulated vehicle over the empty scene, the eye on a point 20 m ahead.
struct OpenSky {
  explicit OpenSky(double throttle_value) : throttle(throttle_value) {}
  const traj::AnalyticDistanceField world = test::emptyScene();
  sim::SimVehicle vehicle;
  bool placed = (vehicle.reset(test::kDronePosition, 0.0), true);  // before the runtime sees it
  TruthDepthCamera depth{world, vehicle};
  FixatingOperator eye{vehicle, {20.0, 0.0, 1.0}};
  Throttle throttle;
  Runtime runtime{{}, vehicle, depth, geometry::CameraModel{}, throttle, &eye};
};

// A vehicle pushed off its reference (a gust: 0.3 m aside, at rest) is replanned for from where
// it is, not from where the reference says it should be; one within the tracking allowance keeps
// the reference's continuity.
TEST(Runtime, AReplanStartsFromTheVehicleWhenItIsOffTheReference) {
  OpenSky sky(0.6);
  sim::SimVehicle& vehicle = sky.vehicle;
  Runtime& runtime = sky.runtime;
  fly(runtime, vehicle, sky.world, 0.0, 2.0);
  ASSERT_EQ(runtime.mode(), Mode::kFlying);
  const double allowance = runtime.config().tracking_allowance;
  // on the reference: the replan's start is the reference's point, within the allowance
  double t = 2.0;
  auto untilTheNextReplan = [&] {
    for (const int before = runtime.stats().replans; runtime.stats().replans == before;) {
      t += 0.01;
      vehicle.advanceTo(t);
      runtime.tick(t);
    }
  };
  untilTheNextReplan();
  ASSERT_EQ(runtime.stats().history.back().status, planner::PlanStatus::kPlanned);
  const double on = (runtime.trajectory().position(0.0) - vehicle.state().position).norm();
  EXPECT_LE(on, allowance);
  EXPECT_GT(on, 0.0);  // the reference's point, not the vehicle's
  // pushed aside
  const Eigen::Vector3d pushed = vehicle.state().position + Eigen::Vector3d(0.0, 0.3, 0.0);
  vehicle.reset(pushed, 0.0, t);
  untilTheNextReplan();
  ASSERT_EQ(runtime.stats().history.back().status, planner::PlanStatus::kPlanned);
  EXPECT_LT((runtime.trajectory().position(0.0) - vehicle.state().position).norm(), 1e-9);
  EXPECT_LT((runtime.trajectory().velocity(0.0) - vehicle.state().velocity).norm(), 1e-9);
}

TEST(Runtime, AStaleThrottleBrakesToAHover) {
  const traj::AnalyticDistanceField world = test::emptyScene();
  sim::SimVehicle vehicle;
  vehicle.reset(test::kDronePosition, 0.0);
  TruthDepthCamera depth(world, vehicle);
  FixatingOperator eye(vehicle, {20.0, 0.0, 1.0});
  Throttle throttle(0.8, 2.0);  // the radio link is lost at 2 s
  Runtime runtime({}, vehicle, depth, geometry::CameraModel{}, throttle, &eye);
  fly(runtime, vehicle, world, 0.0, 2.0);
  EXPECT_EQ(runtime.mode(), Mode::kFlying);
  const double speed = vehicle.state().velocity.norm();
  EXPECT_GT(speed, 0.8);
  fly(runtime, vehicle, world, 2.01, 2.5);
  // the brake started within 0.3 s + one tick of the loss
  EXPECT_GE(runtime.stats().brakes, 1);
  EXPECT_NE(runtime.mode(), Mode::kFlying);
  EXPECT_EQ(runtime.modeReason(), "throttle stale");
}

// Somebody else flies the vehicle (a flight controller outside our mode): suspended, the runtime
// commands nothing and says why; resumed, it starts afresh where the vehicle is then, not where it
// was, and flies again.
TEST(Runtime, SuspendedItCommandsNothingAndResumesWhereTheVehicleIsThen) {
  OpenSky sky(0.8);
  const traj::AnalyticDistanceField& world = sky.world;
  sim::SimVehicle& vehicle = sky.vehicle;
  Throttle& throttle = sky.throttle;
  Runtime& runtime = sky.runtime;
  fly(runtime, vehicle, world, 0.0, 1.5);
  ASSERT_EQ(runtime.mode(), Mode::kFlying);
  runtime.suspend("the flight controller is in POSCTL");
  EXPECT_EQ(runtime.mode(), Mode::kHover);
  EXPECT_EQ(runtime.modeReason(), "the flight controller is in POSCTL");
  EXPECT_EQ(runtime.trajectory().pieceCount(), 0);
  // The safety pilot flies it 1 m up and to the side.
  link::TrajectorySetpoint elsewhere;
  elsewhere.position = vehicle.state().position + Eigen::Vector3d(0.0, 1.0, 1.0);
  vehicle.command(elsewhere);
  vehicle.advanceTo(6.0);
  const Eigen::Vector3d there = vehicle.state().position;
  throttle.set(0.0);  // resumed with the throttle at rest: no plan flies
  fly(runtime, vehicle, world, 6.01, 6.5);
  EXPECT_NE(runtime.modeReason(), "the flight controller is in POSCTL");  // no longer true
  EXPECT_LT((vehicle.state().position - there).norm(), 0.02);  // holding where it was taken to
  throttle.set(0.8);
  fly(runtime, vehicle, world, 6.51, 8.0);
  EXPECT_EQ(runtime.mode(), Mode::kFlying);
  EXPECT_GT(vehicle.state().velocity.norm(), 0.5);
}

TEST(Runtime, ALongBlinkBrakesToAHoverAndSaysGazeLost) {
  const traj::AnalyticDistanceField world = test::emptyScene();
  sim::SimVehicle vehicle;
  vehicle.reset(test::kDronePosition, 0.0);
  TruthDepthCamera depth(world, vehicle);
  FixatingOperator eye(vehicle, {20.0, 0.0, 1.0}, 2.0);  // eyes closed from 2 s on
  Throttle throttle(0.8);
  Runtime runtime({}, vehicle, depth, geometry::CameraModel{}, throttle, &eye);
  fly(runtime, vehicle, world, 0.0, 2.0);
  const bool flying_at_2 = runtime.mode() == Mode::kFlying;
  const double speed_at_2 = vehicle.state().velocity.norm();
  // Nobody steers: the drone hovers within stale_input_s + lost_input_stop_s (+ a tick) of the
  // last sample, whatever its speed (the brake's 2 v / a at 3 m/s^2 would take longer above
  // 0.9 m/s).
  double hover_at = -1.0;
  for (int k = 201; k <= 500 && hover_at < 0.0; ++k) {
    fly(runtime, vehicle, world, k * 0.01, k * 0.01);
    if (runtime.mode() == Mode::kHover) hover_at = k * 0.01;
  }
  fly(runtime, vehicle, world, 4.0, 5.0);
  EXPECT_TRUE(flying_at_2);
  EXPECT_GT(speed_at_2, 1.2) << "fast enough that the gentle brake alone would be late";
  ASSERT_GT(hover_at, 0.0) << "no hover by 5 s";
  const RuntimeConfig c;
  EXPECT_LE(hover_at - 2.0, c.stale_input_s + c.lost_input_stop_s + 0.011)
      << "hovering " << hover_at - 2.0 << " s after the eyes closed, from " << speed_at_2 << " m/s";
  EXPECT_EQ(runtime.mode(), Mode::kHover);
  EXPECT_EQ(runtime.modeReason(), "gaze lost");
  EXPECT_LT(vehicle.state().velocity.norm(), 0.1) << "it stopped";
}

// A depth camera whose frames have the wrong size: each is dropped, counted and explained; the
// runtime keeps running (and, with no frame to plan on, holds its hover).
class WrongSizeCamera final : public link::DepthCamera {
 public:
  const geometry::CameraModel& model() const override { return camera_; }
  std::optional<link::DepthFrame> poll(double now) override {
    link::DepthFrame f;
    f.t = now;
    f.image = geometry::DepthImage(320, 240);
    return f;
  }

 private:
  geometry::CameraModel camera_;
};

TEST(Runtime, DropsAMalformedDepthFrameAndKeepsRunning) {
  sim::SimVehicle vehicle;
  vehicle.reset(test::kDronePosition, 0.0);
  WrongSizeCamera depth;
  FixatingOperator eye(vehicle, {8.0, 0.0, 1.0});
  Throttle throttle(0.5);
  Runtime runtime({}, vehicle, depth, geometry::CameraModel{}, throttle, &eye);
  for (int k = 0; k <= 50; ++k) {
    vehicle.advanceTo(k * 0.01);
    runtime.tick(k * 0.01);
  }
  EXPECT_EQ(runtime.stats().bad_depth_frames, 51);
  EXPECT_EQ(runtime.stats().depth_frames, 0);
  EXPECT_NE(runtime.stats().last_error.find("depth frame: "), std::string::npos);
  EXPECT_EQ(runtime.mode(), Mode::kHover);
  EXPECT_LT((vehicle.state().position - test::kDronePosition).norm(), 1e-3);
}

TEST(Runtime, RejectsABadConfigAndAMissingIntentSource) {
  sim::SimVehicle vehicle;
  const traj::AnalyticDistanceField world;
  TruthDepthCamera depth(world, vehicle);
  Throttle throttle(0.5);
  RuntimeConfig bad;
  bad.stale_input_s = -1.0;
  EXPECT_THROW(Runtime(bad, vehicle, depth, geometry::CameraModel{}, throttle, nullptr),
               std::invalid_argument);
  EXPECT_THROW(Runtime({}, vehicle, depth, geometry::CameraModel{}, throttle, nullptr),
               std::invalid_argument);
}

}  // namespace
}  // namespace gpa::runtime
