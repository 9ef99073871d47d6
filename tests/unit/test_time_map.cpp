// The C2 time map: round trips, continuity at tau = 0 and its derivative against central
// differences.
#include <gtest/gtest.h>

#include <cmath>

#include "planner/traj/time_map.hpp"

using namespace gpa::traj;

TEST(TimeMap, RoundTripsOverManyDecades) {
  for (double T = 1e-3; T < 1e3; T *= 1.37) {
    EXPECT_NEAR(durationFromTau(tauFromDuration(T)), T, 1e-12 * std::max(1.0, T)) << T;
  }
}

TEST(TimeMap, IsPositiveAndMonotone) {
  double previous = 0.0;
  for (double tau = -50.0; tau < 50.0; tau += 0.01) {
    const double T = durationFromTau(tau);
    EXPECT_GT(T, 0.0);
    EXPECT_GT(T, previous);
    previous = T;
  }
}

TEST(TimeMap, IsC2AtZero) {
  const double h = 1e-5;
  EXPECT_DOUBLE_EQ(durationFromTau(0.0), 1.0);
  EXPECT_NEAR(durationDerivative(-h), durationDerivative(h), 1e-4);
  // Second derivative from each side: both equal 1.
  const double left = (durationDerivative(0.0) - durationDerivative(-h)) / h;
  const double right = (durationDerivative(h) - durationDerivative(0.0)) / h;
  EXPECT_NEAR(left, 1.0, 1e-4);
  EXPECT_NEAR(right, 1.0, 1e-4);
}

TEST(TimeMap, DerivativeMatchesFiniteDifferences) {
  for (double tau = -8.0; tau <= 8.0; tau += 0.37) {
    const double h = 1e-6 * std::max(1.0, std::abs(tau));
    const double fd = (durationFromTau(tau + h) - durationFromTau(tau - h)) / (2.0 * h);
    const double exact = durationDerivative(tau);
    EXPECT_NEAR(exact, fd, 1e-6 * std::max(1.0, std::abs(exact))) << tau;
  }
}
