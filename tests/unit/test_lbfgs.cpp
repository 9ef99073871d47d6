// L-BFGS with the Lewis-Overton line search: smooth and nonsmooth problems with known minima,
// the project's cubic-hinge penalty shape, status codes, non-finite costs and the step bound.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "common/random_spd.hpp"
#include "planner/traj/lbfgs.hpp"

namespace lb = gpa::traj::lbfgs;
using Eigen::VectorXd;

namespace {

double sgn(double v) { return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0); }

// Extended Rosenbrock: n/2 independent 2-D Rosenbrock pairs, unique minimum at ones.
double extendedRosenbrock(const VectorXd& x, VectorXd& g) {
  double f = 0.0;
  for (Eigen::Index i = 0; i + 1 < x.size(); i += 2) {
    const double t1 = 1.0 - x[i];
    const double t2 = x[i + 1] - x[i] * x[i];
    f += t1 * t1 + 100.0 * t2 * t2;
    g[i] = -2.0 * t1 - 400.0 * x[i] * t2;
    g[i + 1] = 200.0 * t2;
  }
  return f;
}

VectorXd rosenbrockStart(int n) {
  VectorXd x(n);
  for (int i = 0; i < n; ++i) x[i] = (i % 2 == 0) ? -1.2 : 1.0;
  return x;
}

bool convergedOrStalled(lb::Status s) {
  return lb::isConverged(s) || s == lb::Status::kLineSearchFailed;
}

}  // namespace

TEST(Lbfgs, StatusStringsAndConvergence) {
  EXPECT_STREQ(lb::toString(lb::Status::kLineSearchFailed), "line_search_failed");
  EXPECT_STREQ(lb::toString(lb::Status::kGradientTolerance), "gradient_tolerance");
  EXPECT_STREQ(lb::toString(lb::Status::kNonFiniteStart), "non_finite_start");
  EXPECT_TRUE(lb::isConverged(lb::Status::kGradientTolerance));
  EXPECT_TRUE(lb::isConverged(lb::Status::kRelativeDecrease));
  EXPECT_FALSE(lb::isConverged(lb::Status::kMaxIterations));
  EXPECT_FALSE(lb::isConverged(lb::Status::kLineSearchFailed));
  EXPECT_FALSE(lb::isConverged(lb::Status::kCancelled));
}

TEST(Lbfgs, RandomSpdQuadraticMatchesLinearSolve) {
  const int n = 30;
  const gpa::test::SpdQuadratic q = gpa::test::randomSpdQuadratic(n, 7, 0.1);
  const VectorXd& x_star = q.minimiser;
  const VectorXd& b = q.b;

  VectorXd x = VectorXd::Zero(n);
  lb::Parameters p;
  p.g_epsilon = 1e-8;  // f is only accurate to ~1e-14 * |f|, which limits reachable ||g||
  p.past = 0;
  const auto r = lb::minimize(x, q, p);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance) << lb::toString(r.status);
  EXPECT_LT((x - x_star).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(r.cost, -0.5 * b.dot(x_star), 1e-10);
  EXPECT_GE(r.evaluations, r.iterations + 1);
}

TEST(Lbfgs, Rosenbrock2D) {
  VectorXd x = rosenbrockStart(2);
  lb::Parameters p;
  p.g_epsilon = 1e-9;
  p.past = 0;
  const auto r = lb::minimize(x, extendedRosenbrock, p);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(2)).norm(), 1e-6);
  EXPECT_LT(r.cost, 1e-12);
  EXPECT_LT(r.iterations, 100);
}

TEST(Lbfgs, Rosenbrock10D) {
  VectorXd x = rosenbrockStart(10);
  lb::Parameters p;
  p.g_epsilon = 1e-9;
  p.past = 0;
  const auto r = lb::minimize(x, extendedRosenbrock, p);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(10)).norm(), 1e-6);
  EXPECT_LT(r.cost, 1e-12);
}

TEST(Lbfgs, DefaultStoppingTestsReachRosenbrockMinimum) {
  VectorXd x = rosenbrockStart(2);
  const auto r = lb::minimize(x, extendedRosenbrock);
  EXPECT_TRUE(lb::isConverged(r.status)) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(2)).norm(), 1e-3);
}

TEST(Lbfgs, RelativeDecreaseStopsWhenGradientTestDisabled) {
  VectorXd x = rosenbrockStart(4);
  lb::Parameters p;
  p.g_epsilon = 0.0;
  p.delta = 1e-6;
  const auto r = lb::minimize(x, extendedRosenbrock, p);
  EXPECT_EQ(r.status, lb::Status::kRelativeDecrease) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(4)).norm(), 1e-5);
}

// f = |x1| + 2|x2 - 1|: polyhedral, minimum 0 at the kink (0, 1).
TEST(Lbfgs, NonsmoothAbsoluteValues) {
  VectorXd x(2);
  x << 2.3, -1.7;
  lb::Parameters p;
  p.g_epsilon = 0.0;
  p.delta = 1e-12;
  const auto r = lb::minimize(
      x,
      [](const VectorXd& v, VectorXd& g) {
        g << sgn(v[0]), 2.0 * sgn(v[1] - 1.0);
        return std::abs(v[0]) + 2.0 * std::abs(v[1] - 1.0);
      },
      p);
  EXPECT_TRUE(convergedOrStalled(r.status)) << lb::toString(r.status);
  EXPECT_LT(std::abs(x[0]), 1e-6);
  EXPECT_LT(std::abs(x[1] - 1.0), 1e-6);
  EXPECT_LT(r.cost, 1e-6);
}

// max of ||x - c_i||^2 over the vertices c_i of an equilateral triangle of circumradius rho
// centred at (0.5, -0.25): minimum rho^2 at the centre, where all three pieces are active.
TEST(Lbfgs, NonsmoothMaxOfQuadratics) {
  const double rho = 2.0;
  const Eigen::Vector2d centre(0.5, -0.25);
  Eigen::Matrix<double, 2, 3> c;
  for (int i = 0; i < 3; ++i) {
    const double a = 0.3 + 2.0 * std::numbers::pi * i / 3.0;
    c.col(i) = centre + rho * Eigen::Vector2d(std::cos(a), std::sin(a));
  }
  VectorXd x(2);
  x << 5.0, 4.0;
  lb::Parameters p;
  p.g_epsilon = 0.0;
  p.delta = 1e-12;
  const auto r = lb::minimize(
      x,
      [&](const VectorXd& v, VectorXd& g) {
        int best = 0;
        double f = -1.0;
        for (int i = 0; i < 3; ++i) {
          const double fi = (v - c.col(i)).squaredNorm();
          if (fi > f) {
            f = fi;
            best = i;
          }
        }
        g = 2.0 * (v - c.col(best));
        return f;
      },
      p);
  EXPECT_TRUE(convergedOrStalled(r.status)) << lb::toString(r.status);
  EXPECT_LT((x - centre).norm(), 1e-5);
  EXPECT_NEAR(r.cost, rho * rho, 1e-8);
}

// Weighted L1-regularised least squares, 0.5 sum w_i (x_i - a_i)^2 + lambda ||x||_1, solved in
// closed form by soft thresholding; two components sit exactly on the kink at zero. Limited memory
// fills up with kink-dominated pairs, so the iterate stalls near (not at) the minimiser: the cost
// is tight, the point only to ~sqrt of it (Lewis & Overton 2013 analyse full BFGS).
TEST(Lbfgs, NonsmoothL1RegularisedLeastSquares) {
  const int n = 5;
  VectorXd w(n), a(n);
  w << 1.0, 2.0, 3.0, 4.0, 0.8;
  a << 2.0, -0.1, -1.5, 0.05, 1.0;
  const double lambda = 0.4;
  VectorXd x_star(n);
  for (int i = 0; i < n; ++i) {
    x_star[i] = sgn(a[i]) * std::max(std::abs(a[i]) - lambda / w[i], 0.0);
  }
  VectorXd x = VectorXd::Constant(n, 1.0);
  lb::Parameters p;
  p.g_epsilon = 0.0;
  p.delta = 1e-12;
  const auto r = lb::minimize(
      x,
      [&](const VectorXd& v, VectorXd& g) {
        double f = 0.0;
        for (int i = 0; i < n; ++i) {
          f += 0.5 * w[i] * (v[i] - a[i]) * (v[i] - a[i]) + lambda * std::abs(v[i]);
          g[i] = w[i] * (v[i] - a[i]) + lambda * sgn(v[i]);
        }
        return f;
      },
      p);
  EXPECT_TRUE(convergedOrStalled(r.status)) << lb::toString(r.status);
  EXPECT_LT((x - x_star).lpNorm<Eigen::Infinity>(), 2e-4);
  double f_star = 0.0;
  for (int i = 0; i < n; ++i) {
    f_star += 0.5 * w[i] * (x_star[i] - a[i]) * (x_star[i] - a[i]) + lambda * std::abs(x_star[i]);
  }
  EXPECT_NEAR(r.cost, f_star, 1e-8);
}

// Nesterov's nonsmooth Chebyshev-Rosenbrock function, n = 2 (Lewis & Overton 2013 use it too):
// f = 1/4 (x1 - 1)^2 + |x2 - 2 x1^2 + 1|, minimum 0 at (1, 1).
TEST(Lbfgs, NonsmoothChebyshevRosenbrock) {
  VectorXd x(2);
  x << -1.2, 1.0;  // Nesterov's (-1, 1) lies on the kink, where our subgradient is no help
  lb::Parameters p;
  p.g_epsilon = 0.0;
  p.delta = 1e-14;
  const auto r = lb::minimize(
      x,
      [](const VectorXd& v, VectorXd& g) {
        const double inner = v[1] - 2.0 * v[0] * v[0] + 1.0;
        g << 0.5 * (v[0] - 1.0) - 4.0 * v[0] * sgn(inner), sgn(inner);
        return 0.25 * (v[0] - 1.0) * (v[0] - 1.0) + std::abs(inner);
      },
      p);
  EXPECT_TRUE(convergedOrStalled(r.status)) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(2)).norm(), 1e-4);
  EXPECT_LT(r.cost, 1e-8);
}

// The project's penalty shape: cubic hinge max(||x||^2 - 1, 0)^3 (a velocity limit) against a
// linear pull -a'x. The minimiser is t a/||a|| with 6 t (t^2 - 1)^2 = ||a||, t > 1.
TEST(Lbfgs, CubicHingeAgainstLinearPull) {
  Eigen::Vector3d a(2.0, -1.0, 0.5);
  double lo = 1.0, hi = 10.0;
  for (int i = 0; i < 200; ++i) {
    const double t = 0.5 * (lo + hi);
    (6.0 * t * (t * t - 1.0) * (t * t - 1.0) < a.norm() ? lo : hi) = t;
  }
  const Eigen::Vector3d x_star = 0.5 * (lo + hi) * a.normalized();

  VectorXd x = VectorXd::Zero(3);
  lb::Parameters p;
  p.g_epsilon = 1e-10;
  p.past = 0;
  const auto r = lb::minimize(
      x,
      [&](const VectorXd& v, VectorXd& g) {
        const double h = std::max(v.squaredNorm() - 1.0, 0.0);
        g = 6.0 * h * h * v - a;
        return h * h * h - a.dot(v);
      },
      p);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance) << lb::toString(r.status);
  EXPECT_LT((x - x_star).norm(), 1e-8);
}

TEST(Lbfgs, MaxIterationsHonoured) {
  VectorXd x = rosenbrockStart(2);
  lb::Parameters p;
  p.max_iterations = 5;
  int calls = 0;
  lb::Callbacks cb;
  cb.progress = [&](const VectorXd&, double, int k) {
    EXPECT_EQ(k, ++calls);
    return true;
  };
  const auto r = lb::minimize(x, extendedRosenbrock, p, cb);
  EXPECT_EQ(r.status, lb::Status::kMaxIterations) << lb::toString(r.status);
  EXPECT_EQ(r.iterations, 5);
  EXPECT_EQ(calls, 5);
  EXPECT_LT(r.cost, 24.2);  // f at the start
}

TEST(Lbfgs, ProgressCallbackCancels) {
  VectorXd x = rosenbrockStart(2);
  VectorXd seen;
  double seen_f = 0.0;
  lb::Callbacks cb;
  cb.progress = [&](const VectorXd& v, double f, int k) {
    seen = v;
    seen_f = f;
    return k < 3;
  };
  const auto r = lb::minimize(x, extendedRosenbrock, {}, cb);
  EXPECT_EQ(r.status, lb::Status::kCancelled) << lb::toString(r.status);
  EXPECT_EQ(r.iterations, 3);
  EXPECT_EQ(x, seen);
  EXPECT_EQ(r.cost, seen_f);
}

TEST(Lbfgs, RejectsInvalidParameters) {
  int evaluations = 0;
  const lb::Objective quad = [&](const VectorXd& v, VectorXd& g) {
    ++evaluations;
    g = 2.0 * v;
    return v.squaredNorm();
  };
  std::vector<lb::Parameters> bad(12);
  bad[0].memory = 0;
  bad[1].g_epsilon = -1.0;
  bad[2].g_epsilon = std::numeric_limits<double>::quiet_NaN();
  bad[3].past = -1;
  bad[4].delta = -1e-3;
  bad[5].max_iterations = -2;
  bad[6].max_linesearch = 0;
  bad[7].min_step = 0.0;
  bad[8].max_step = bad[8].min_step;
  bad[9].s_curv_coeff = bad[9].f_dec_coeff;
  bad[10].s_curv_coeff = 1.0;
  bad[11].machine_prec = 0.0;
  for (std::size_t i = 0; i < bad.size(); ++i) {
    VectorXd x = VectorXd::Ones(2);
    const auto r = lb::minimize(x, quad, bad[i]);
    EXPECT_EQ(r.status, lb::Status::kInvalidParameters) << i;
    EXPECT_EQ(r.evaluations, 0) << i;
    EXPECT_EQ(x, VectorXd::Ones(2)) << i;
  }
  VectorXd empty;
  EXPECT_EQ(lb::minimize(empty, quad).status, lb::Status::kInvalidParameters);
  VectorXd x = VectorXd::Ones(2);
  EXPECT_EQ(lb::minimize(x, lb::Objective{}).status, lb::Status::kInvalidParameters);
  EXPECT_EQ(evaluations, 0);
}

TEST(Lbfgs, RejectsNonFiniteStart) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VectorXd x(2);
  x << 1.0, nan;
  const lb::Objective quad = [](const VectorXd& v, VectorXd& g) {
    g = 2.0 * v;
    return v.squaredNorm();
  };
  EXPECT_EQ(lb::minimize(x, quad).status, lb::Status::kNonFiniteStart);

  x << 1.0, 2.0;
  const auto r = lb::minimize(x, [&](const VectorXd&, VectorXd& g) {
    g.setZero();
    return nan;
  });
  EXPECT_EQ(r.status, lb::Status::kNonFiniteStart);
  EXPECT_EQ(r.evaluations, 1);
  EXPECT_EQ(x, Eigen::Vector2d(1.0, 2.0));

  const auto r2 = lb::minimize(x, [&](const VectorXd&, VectorXd& g) {
    g << 1.0, std::numeric_limits<double>::infinity();
    return 0.0;
  });
  EXPECT_EQ(r2.status, lb::Status::kNonFiniteStart);
}

TEST(Lbfgs, StationaryStartStopsImmediately) {
  VectorXd x = VectorXd::Ones(4);
  lb::Parameters p;
  p.g_epsilon = 0.0;  // an exactly zero gradient stops even with the test disabled
  const auto r = lb::minimize(
      x,
      [](const VectorXd& v, VectorXd& g) {
        g = 2.0 * (v - VectorXd::Ones(4));
        return (v - VectorXd::Ones(4)).squaredNorm();
      },
      p);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(r.evaluations, 1);
}

// The cost is NaN outside the ball of radius 3 (think of a trajectory whose durations blew up).
// With the minimiser inside, the solve converges; with the cost decreasing towards the boundary,
// it ends in kLineSearchFailed at the last accepted, finite point.
TEST(Lbfgs, NanBeyondRadiusIsTreatedAsTooFar) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double radius = 3.0;
  {
    VectorXd x(2);
    x << 0.1, 0.1;
    const Eigen::Vector2d c(2.0, -1.5);
    const auto r = lb::minimize(x, [&](const VectorXd& v, VectorXd& g) {
      g = 50.0 * (v - c);  // steep: the first steps overshoot into the NaN region
      if (v.norm() > radius) return nan;
      return 25.0 * (v - c).squaredNorm();
    });
    EXPECT_TRUE(lb::isConverged(r.status)) << lb::toString(r.status);
    EXPECT_LT((x - c).norm(), 1e-4);
  }
  {
    VectorXd x(2);
    x << 0.0, 0.0;
    VectorXd last_accepted = x;
    lb::Callbacks cb;
    cb.progress = [&](const VectorXd& v, double, int) {
      last_accepted = v;
      return true;
    };
    lb::Parameters p;
    p.past = 0;
    const auto r = lb::minimize(
        x,
        [&](const VectorXd& v, VectorXd& g) {
          g << -1.0, -0.5;
          if (v.norm() > radius) return nan;
          return -v[0] - 0.5 * v[1];
        },
        p, cb);
    EXPECT_EQ(r.status, lb::Status::kLineSearchFailed) << lb::toString(r.status);
    EXPECT_TRUE(x.allFinite());
    EXPECT_TRUE(std::isfinite(r.cost));
    EXPECT_LE(x.norm(), radius);
    EXPECT_EQ(x, last_accepted);
    EXPECT_DOUBLE_EQ(r.cost, -x[0] - 0.5 * x[1]);
  }
}

// A step bound of 0.05 / ||d|| caps every trial displacement at 0.05: no evaluated point may lie
// farther than that from the point its line search started from, and the solve still converges.
TEST(Lbfgs, StepBoundIsRespected) {
  const double max_move = 0.05;
  VectorXd base;
  double allowed = std::numeric_limits<double>::infinity();
  int bound_calls = 0;
  double worst_ratio = 0.0;
  lb::Callbacks cb;
  cb.step_bound = [&](const VectorXd& x, const VectorXd& d) {
    ++bound_calls;
    base = x;
    allowed = max_move;
    return max_move / d.norm();
  };
  VectorXd x = rosenbrockStart(2);
  lb::Parameters p;
  p.g_epsilon = 1e-8;
  p.past = 0;
  const auto r = lb::minimize(
      x,
      [&](const VectorXd& v, VectorXd& g) {
        if (base.size() > 0) worst_ratio = std::max(worst_ratio, (v - base).norm() / allowed);
        return extendedRosenbrock(v, g);
      },
      p, cb);
  EXPECT_EQ(r.status, lb::Status::kGradientTolerance) << lb::toString(r.status);
  EXPECT_LT((x - VectorXd::Ones(2)).norm(), 1e-5);
  EXPECT_EQ(bound_calls, r.iterations);  // once per line search
  EXPECT_LE(worst_ratio, 1.0 + 1e-12);
  EXPECT_GT(r.iterations, 30);  // the 2.6-long path needs many capped steps

  // A NaN or non-positive bound admits no step.
  cb.step_bound = [](const VectorXd&, const VectorXd&) { return -1.0; };
  x = rosenbrockStart(2);
  EXPECT_EQ(lb::minimize(x, extendedRosenbrock, p, cb).status, lb::Status::kLineSearchFailed);
  EXPECT_EQ(x, rosenbrockStart(2));
}
