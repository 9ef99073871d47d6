// Central finite differences for gradient checks.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <functional>

namespace gpa::test {

// Fourth-order central difference of f at x along coordinate i, step relative to |x_i|:
// truncation O(h^4) and round-off O(eps f / h) both stay far below the 1e-6 criterion.
inline double centralDifference(const std::function<double(const Eigen::VectorXd&)>& f,
                                Eigen::VectorXd x, int i, double rel_step = 1e-4) {
  const double h = rel_step * std::max(1.0, std::abs(x(i)));
  const double x0 = x(i);
  auto at = [&](double offset) {
    x(i) = x0 + offset;
    return f(x);
  };
  return (-at(2 * h) + 8.0 * at(h) - 8.0 * at(-h) + at(-2 * h)) / (12.0 * h);
}

// Relative error |a - b| / max(scale, |a|, |b|): the 1e-6 criterion of the gradient checks.
inline double relativeError(double a, double b, double scale = 1e-8) {
  return std::abs(a - b) / std::max({scale, std::abs(a), std::abs(b)});
}

}  // namespace gpa::test
