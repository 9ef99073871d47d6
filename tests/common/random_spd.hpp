// A seeded random strictly convex quadratic f = x^T A x / 2 - b^T x with A = B B^T / n + shift I,
// and its exact minimiser A^-1 b: test material for the L-BFGS tests.
#pragma once

#include <Eigen/Dense>
#include <random>

namespace gpa::test {

struct SpdQuadratic {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
  Eigen::VectorXd minimiser;
  double operator()(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
    g.noalias() = A * x - b;
    return 0.5 * x.dot(A * x) - b.dot(x);
  }
};

inline SpdQuadratic randomSpdQuadratic(int n, unsigned seed, double shift) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal;
  Eigen::MatrixXd B(n, n);
  SpdQuadratic q;
  q.b.resize(n);
  for (int i = 0; i < n; ++i) {
    q.b[i] = normal(rng);
    for (int j = 0; j < n; ++j) B(i, j) = normal(rng);
  }
  q.A = B * B.transpose() / n + shift * Eigen::MatrixXd::Identity(n, n);
  q.minimiser = q.A.ldlt().solve(q.b);
  return q;
}

}  // namespace gpa::test
