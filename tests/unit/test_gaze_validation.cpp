// The eye tracker's validation against analytic angles: pixels in the camera's horizontal plane
// (their rays' angle is the difference of atan((x - cx) / fx)), and pairs symmetric about the
// principal point (2 atan(h / fy) apart, their mean on the axis); the settle time, blinks, a target
// not looked at and the calls out of order.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "server/onboard/app/gaze_validation.hpp"

namespace gpa::app {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// The normalised image point of pixel centre (x, y) (pixel = u W - 0.5).
struct Normalised {
  double u, v;
};
Normalised at(const geometry::PinholeIntrinsics& k, double x, double y) {
  return {(x + 0.5) / k.width, (y + 0.5) / k.height};
}

TEST(GazeValidation, AccuracyAndPrecisionAreTheAnglesOfTheCameraModel) {
  const geometry::PinholeIntrinsics k;  // 640 x 480, f 387.229, centre (319.5, 239.5)
  GazeValidation validation(k);
  validation.begin();
  EXPECT_TRUE(validation.active());
  // Target 4, the centre: samples alternate 12 px above and below the principal point.
  ASSERT_EQ(validation.show(4, 10.0), "");
  const Normalised wild = at(k, 600, 50);
  validation.record(wild.u, wild.v, 1.0, 10.2);  // the saccade towards it: within the settle time
  const double h = 12.0;
  const int n = 40;
  for (int i = 0; i < n; ++i) {
    const Normalised p = at(k, k.cx, k.cy + (i % 2 ? h : -h));
    validation.record(p.u, p.v, 0.9, 10.5 + i * 0.02);
  }
  const Normalised blink = at(k, 0, 0);
  validation.record(blink.u, blink.v, 0.1, 11.0);  // low confidence: left out
  // Target 5, (0.9, 0.5): every sample 20 px to its right, in the horizontal plane.
  ASSERT_EQ(validation.show(5, 12.0), "");
  const double x5 = 0.9 * k.width - 0.5;
  const int m = 30;
  for (int i = 0; i < m; ++i) {
    const Normalised p = at(k, x5 + 20.0, k.cy);
    validation.record(p.u, p.v, 1.0, 12.6 + i * 0.02);
  }
  // Target 0: three samples only, fewer than min_samples: not looked at.
  ASSERT_EQ(validation.show(0, 14.0), "");
  for (int i = 0; i < 3; ++i) validation.record(0.1, 0.1, 1.0, 14.6 + i * 0.02);
  const auto r = validation.finish(16.0);
  ASSERT_TRUE(r);
  EXPECT_FALSE(validation.active());
  ASSERT_EQ(r->targets.size(), 3u);
  EXPECT_EQ(r->targets[0].samples, n);
  EXPECT_NEAR(*r->targets[0].error_deg, 0.0, 1e-9);
  const double e5 = (std::atan((x5 + 20.0 - k.cx) / k.fx) - std::atan((x5 - k.cx) / k.fx)) * kDeg;
  EXPECT_EQ(r->targets[1].samples, m);
  EXPECT_NEAR(*r->targets[1].error_deg, e5, 1e-9);
  EXPECT_EQ(r->targets[2].samples, 3);
  EXPECT_FALSE(r->targets[2].error_deg.has_value());
  EXPECT_NEAR(*r->accuracy_deg, 0.5 * e5, 1e-9);
  // Successive samples: n - 1 pairs 2 atan(h / fy) apart, m - 1 + 2 pairs none apart.
  const double step = 2.0 * std::atan(h / k.fy) * kDeg;
  EXPECT_NEAR(*r->precision_deg, step * std::sqrt((n - 1.0) / ((n - 1.0) + (m - 1.0) + 2.0)), 1e-9);
  EXPECT_EQ(r->samples, n + m + 3);
  EXPECT_FALSE(validation.finish(17.0).has_value()) << "finished once";
}

TEST(GazeValidation, CallsOutOfOrderAreRefusedByName) {
  GazeValidation validation(geometry::PinholeIntrinsics{});
  EXPECT_EQ(validation.show(0, 1.0), "no validation has begun (gaze_validation_begin)");
  validation.record(0.5, 0.5, 1.0, 1.0);  // ignored: nothing shows
  validation.begin();
  EXPECT_EQ(validation.show(9, 1.0), "index: 9 is outside 0..8");
  EXPECT_EQ(validation.show(-1, 1.0), "index: -1 is outside 0..8");
  const auto r = validation.finish(2.0);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->targets.empty());
  EXPECT_FALSE(r->accuracy_deg.has_value());
  EXPECT_FALSE(r->precision_deg.has_value());
  EXPECT_EQ(GazeValidation::nineTargets().size(), 9u);
  EXPECT_DOUBLE_EQ(GazeValidation::nineTargets()[4].u, 0.5);
}

}  // namespace
}  // namespace gpa::app
