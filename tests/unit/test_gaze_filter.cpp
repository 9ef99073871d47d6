// The gaze filter on synthetic traces with known truth (120 Hz, ~1 degree fixation noise, seeded):
// a steady fixation is found, blinks and glances are rejected, a real shift is followed within
// the window, stale gaze is lost, and bad samples are counted, never taken.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "planner/intent/gaze_filter.hpp"

namespace gpa::intent {
namespace {

constexpr double kRate = 120.0;   // Hz, Pupil Core's usual gaze rate
constexpr double kNoisePx = 6.8;  // ~1 degree at a 387 px focal length

struct Trace {
  GazeFilter filter;
  std::mt19937 rng;
  std::normal_distribution<double> noise{0.0, kNoisePx};
  double t = 0.0;
  explicit Trace(unsigned seed, const GazeFilterConfig& c = {}) : filter(c), rng(seed) {}
  // n samples looking at `p`; returns how many the filter took
  int look(const Eigen::Vector2d& p, int n, double confidence = 0.95) {
    int taken = 0;
    for (int i = 0; i < n; ++i, t += 1.0 / kRate) {
      taken += filter.add({t, p + Eigen::Vector2d(noise(rng), noise(rng)), confidence});
    }
    return taken;
  }
  FilteredGaze now() const { return filter.estimate(t - 1.0 / kRate); }
};

TEST(GazeFilter, FindsASteadyFixationDespiteNoise) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    Trace tr(seed);
    tr.look({320, 240}, 30);
    const FilteredGaze g = tr.now();
    EXPECT_EQ(g.state, GazeState::kFixating);
    EXPECT_LT((g.pixel - Eigen::Vector2d(320, 240)).norm(), 3.0 * kNoisePx / std::sqrt(10.0));
    EXPECT_EQ(g.support, 10);
  }
}

TEST(GazeFilter, IgnoresABlink) {
  Trace tr(7);
  tr.look({400, 200}, 20);
  const Eigen::Vector2d before = tr.now().pixel;
  // 150 ms of blink at 120 Hz: low confidence samples, some with garbage pixels
  EXPECT_EQ(tr.look({0, 479}, 18, 0.1), 0);
  GazeSample nan_sample{tr.t, Eigen::Vector2d(std::nan(""), 3.0), 0.99};
  EXPECT_FALSE(tr.filter.add(nan_sample));
  EXPECT_EQ(tr.filter.blinksRejected(), 19u);
  tr.look({400, 200}, 3);
  const FilteredGaze g = tr.now();
  EXPECT_EQ(g.state, GazeState::kFixating);
  EXPECT_LT((g.pixel - before).norm(), 10.0);
}

TEST(GazeFilter, IgnoresAGlanceAwayAndBack) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    Trace tr(seed);
    tr.look({300, 250}, 20);
    tr.look({520, 90}, 3);  // 25 ms away: a glance
    EXPECT_LT((tr.now().pixel - Eigen::Vector2d(300, 250)).norm(), 10.0);
    tr.look({300, 250}, 4);
    const FilteredGaze g = tr.now();
    EXPECT_EQ(g.state, GazeState::kFixating);
    EXPECT_LT((g.pixel - Eigen::Vector2d(300, 250)).norm(), 10.0);
  }
}

TEST(GazeFilter, FollowsARealShiftWithinTheWindow) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    Trace tr(seed);
    tr.look({300, 250}, 20);
    tr.look({120, 380}, 3);
    EXPECT_LT((tr.now().pixel - Eigen::Vector2d(300, 250)).norm(), 10.0)
        << "3 samples are not yet a shift";
    tr.look({120, 380}, 4);  // 7 samples spanning 50 ms: a new fixation
    FilteredGaze g = tr.now();
    EXPECT_LT((g.pixel - Eigen::Vector2d(120, 380)).norm(), 10.0);
    EXPECT_NE(g.state, GazeState::kLost);
    tr.look({120, 380}, 10);
    g = tr.now();
    EXPECT_EQ(g.state, GazeState::kFixating);
    EXPECT_LT((g.pixel - Eigen::Vector2d(120, 380)).norm(), 3.0 * kNoisePx / std::sqrt(10.0));
  }
}

TEST(GazeFilter, ReportsShiftingRightAfterAShift) {
  Trace tr(3);
  tr.look({300, 250}, 20);
  tr.look({500, 100}, 7);  // 50 ms at the new point: adopted, old samples still in the window
  EXPECT_EQ(tr.now().state, GazeState::kShifting);
  EXPECT_LT((tr.now().pixel - Eigen::Vector2d(500, 100)).norm(), 10.0);
  tr.look({500, 100}, 3);  // the old fixation has left the window
  EXPECT_EQ(tr.now().state, GazeState::kFixating);
}

TEST(GazeFilter, StaleGazeIsLostAndOutOfOrderSamplesAreRejected) {
  Trace tr(5);
  EXPECT_EQ(tr.filter.estimate(0.0).state, GazeState::kLost);  // nothing yet
  tr.look({200, 200}, 12);
  EXPECT_EQ(tr.filter.estimate(tr.t + 0.1).state, GazeState::kFixating);
  const FilteredGaze lost = tr.filter.estimate(tr.t + 0.5);
  EXPECT_EQ(lost.state, GazeState::kLost);
  EXPECT_LT((lost.pixel - Eigen::Vector2d(200, 200)).norm(), 10.0);  // the last known fixation
  EXPECT_FALSE(tr.filter.add({tr.t - 1.0, Eigen::Vector2d(10, 10), 1.0}));
  EXPECT_FALSE(tr.filter.add({std::nan(""), Eigen::Vector2d(10, 10), 1.0}));
  EXPECT_EQ(tr.filter.outOfOrderRejected(), 1u);
}

TEST(GazeFilter, UsesTimestampsNotJustCounts) {
  // four samples 1 ms apart (a saccade's overshoot) are too short to be a fixation
  GazeFilter f;
  double t = 0.0;
  for (int i = 0; i < 20; ++i, t += 1.0 / kRate) f.add({t, Eigen::Vector2d(300, 250), 1.0});
  for (int i = 0; i < 4; ++i, t += 0.001) f.add({t, Eigen::Vector2d(100, 100), 1.0});
  EXPECT_LT((f.estimate(t).pixel - Eigen::Vector2d(300, 250)).norm(), 1e-9);
}

TEST(GazeFilter, RejectsABadConfig) {
  GazeFilterConfig c;
  c.window = 1;
  EXPECT_THROW(GazeFilter{c}, std::invalid_argument);
  c = {};
  c.shift_min_samples = 11;
  EXPECT_EQ(validate(c), "shift_min_samples: must lie in [1, window]");
}

}  // namespace
}  // namespace gpa::intent
