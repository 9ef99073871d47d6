// Our L-BFGS (Lewis-Overton line search) against Debian's liblbfgs (More-Thuente line search) on
// smooth test functions: both must reach the same minimiser, and our final cost must be no worse
// than liblbfgs's beyond a small tolerance. Iteration and evaluation counts of both are printed
// and recorded as test properties.
#include <gtest/gtest.h>
#include <lbfgs.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

#include "common/random_spd.hpp"
#include "planner/traj/lbfgs.hpp"

namespace lb = gpa::traj::lbfgs;
using Eigen::VectorXd;

namespace {

struct PeerRun {
  int status = 0;
  double cost = 0.0;
  int iterations = 0;
  int evaluations = 0;
  VectorXd x;
};

struct PeerContext {
  const lb::Objective* objective;
  VectorXd x, g;  // scratch: the objective takes Eigen vectors
  int evaluations = 0;
  int iterations = 0;
};

lbfgsfloatval_t peerEvaluate(void* instance, const lbfgsfloatval_t* x, lbfgsfloatval_t* g,
                             const int n, const lbfgsfloatval_t /*step*/) {
  auto* ctx = static_cast<PeerContext*>(instance);
  ++ctx->evaluations;
  ctx->x = Eigen::Map<const VectorXd>(x, n);
  const double f = (*ctx->objective)(ctx->x, ctx->g);
  Eigen::Map<VectorXd>(g, n) = ctx->g;
  return f;
}

int peerProgress(void* instance, const lbfgsfloatval_t*, const lbfgsfloatval_t*,
                 const lbfgsfloatval_t, const lbfgsfloatval_t, const lbfgsfloatval_t,
                 const lbfgsfloatval_t, int, int k, int) {
  static_cast<PeerContext*>(instance)->iterations = k;
  return 0;
}

PeerRun runPeer(const VectorXd& x0, const lb::Objective& objective, double epsilon) {
  const int n = static_cast<int>(x0.size());
  PeerContext ctx{&objective, VectorXd(n), VectorXd(n)};
  lbfgs_parameter_t param;
  lbfgs_parameter_init(&param);
  param.m = 8;
  param.epsilon = epsilon;  // ||g||_2 < epsilon * max(1, ||x||_2)
  param.past = 0;
  lbfgsfloatval_t* x = lbfgs_malloc(n);
  Eigen::Map<VectorXd>(x, n) = x0;
  PeerRun run;
  run.status = lbfgs(n, x, &run.cost, peerEvaluate, peerProgress, &ctx, &param);
  run.x = Eigen::Map<VectorXd>(x, n);
  lbfgs_free(x);
  run.iterations = ctx.iterations;
  run.evaluations = ctx.evaluations;
  return run;
}

// Runs both solvers from x0 and checks agreement with each other and with x_star.
void compareWithPeer(const std::string& name, const VectorXd& x0, const lb::Objective& objective,
                     const VectorXd& x_star, double x_tol, double cost_tol,
                     double g_epsilon = 1e-9) {
  lb::Parameters p;
  p.g_epsilon = g_epsilon;
  p.past = 0;
  VectorXd x = x0;
  const lb::Result ours = lb::minimize(x, objective, p);
  const PeerRun peer = runPeer(x0, objective, g_epsilon);

  std::cout << "[ " << name << " ] ours: " << lb::toString(ours.status)
            << " iterations=" << ours.iterations << " evaluations=" << ours.evaluations
            << " cost=" << ours.cost << " | liblbfgs: status=" << peer.status
            << " iterations=" << peer.iterations << " evaluations=" << peer.evaluations
            << " cost=" << peer.cost << std::endl;
  testing::Test::RecordProperty("ours_iterations", ours.iterations);
  testing::Test::RecordProperty("ours_evaluations", ours.evaluations);
  testing::Test::RecordProperty("liblbfgs_iterations", peer.iterations);
  testing::Test::RecordProperty("liblbfgs_evaluations", peer.evaluations);

  EXPECT_TRUE(lb::isConverged(ours.status)) << lb::toString(ours.status);
  // liblbfgs may end in a rounding-error status at such tight tolerances; judge it by its point.
  EXPECT_LT((peer.x - x_star).lpNorm<Eigen::Infinity>(), x_tol) << "liblbfgs missed the minimum";
  EXPECT_LT((x - x_star).lpNorm<Eigen::Infinity>(), x_tol);
  EXPECT_LT((x - peer.x).lpNorm<Eigen::Infinity>(), 2.0 * x_tol);
  EXPECT_LE(ours.cost, peer.cost + cost_tol);
}

double chainedRosenbrock(const VectorXd& x, VectorXd& g) {
  double f = 0.0;
  g.setZero();
  for (Eigen::Index i = 0; i + 1 < x.size(); ++i) {
    const double t1 = 1.0 - x[i];
    const double t2 = x[i + 1] - x[i] * x[i];
    f += t1 * t1 + 100.0 * t2 * t2;
    g[i] += -2.0 * t1 - 400.0 * x[i] * t2;
    g[i + 1] += 200.0 * t2;
  }
  return f;
}

// Extended Powell singular function (More, Garbow & Hillstrom #13): minimum 0 at the origin,
// singular Hessian there, so convergence is only linear and the point tolerance is loose.
double extendedPowell(const VectorXd& x, VectorXd& g) {
  double f = 0.0;
  for (Eigen::Index i = 0; i + 3 < x.size(); i += 4) {
    const double a = x[i] + 10.0 * x[i + 1];
    const double b = x[i + 2] - x[i + 3];
    const double c = x[i + 1] - 2.0 * x[i + 2];
    const double d = x[i] - x[i + 3];
    f += a * a + 5.0 * b * b + c * c * c * c + 10.0 * d * d * d * d;
    g[i] = 2.0 * a + 40.0 * d * d * d;
    g[i + 1] = 20.0 * a + 4.0 * c * c * c;
    g[i + 2] = 10.0 * b - 8.0 * c * c * c;
    g[i + 3] = -10.0 * b - 40.0 * d * d * d;
  }
  return f;
}

// Beale's function: minimum 0 at (3, 0.5).
double beale(const VectorXd& x, VectorXd& g) {
  const double y[3] = {1.5, 2.25, 2.625};
  double f = 0.0;
  g.setZero();
  double xp = 1.0;  // x2^k
  for (int k = 1; k <= 3; ++k) {
    const double dxp = k * xp;  // d(x2^k)/dx2
    xp *= x[1];
    const double r = y[k - 1] - x[0] * (1.0 - xp);
    f += r * r;
    g[0] += -2.0 * r * (1.0 - xp);
    g[1] += 2.0 * r * x[0] * dxp;
  }
  return f;
}

}  // namespace

TEST(LbfgsVsLiblbfgs, Rosenbrock2D) {
  VectorXd x0(2);
  x0 << -1.2, 1.0;
  compareWithPeer("rosenbrock_2d", x0, chainedRosenbrock, VectorXd::Ones(2), 1e-6, 1e-12);
}

TEST(LbfgsVsLiblbfgs, ChainedRosenbrock10D) {
  VectorXd x0 = VectorXd::Zero(10);
  compareWithPeer("chained_rosenbrock_10d", x0, chainedRosenbrock, VectorXd::Ones(10), 1e-6, 1e-12);
}

TEST(LbfgsVsLiblbfgs, ExtendedPowell8D) {
  VectorXd x0(8);
  x0 << 3.0, -1.0, 0.0, 1.0, 3.0, -1.0, 0.0, 1.0;
  compareWithPeer("extended_powell_8d", x0, extendedPowell, VectorXd::Zero(8), 5e-3, 1e-10);
}

TEST(LbfgsVsLiblbfgs, Beale) {
  VectorXd x0(2);
  x0 << 1.0, 1.0;
  VectorXd x_star(2);
  x_star << 3.0, 0.5;
  compareWithPeer("beale", x0, beale, x_star, 1e-6, 1e-12);
}

TEST(LbfgsVsLiblbfgs, RandomSpdQuadratic) {
  const int n = 40;
  const gpa::test::SpdQuadratic q = gpa::test::randomSpdQuadratic(n, 11, 0.05);
  const VectorXd x_star = q.minimiser;
  const lb::Objective quadratic = q;
  // f = O(50) is only accurate to ~1e-14: a tighter gradient test is out of reach of any line
  // search that compares costs (both solvers then stop on rounding).
  compareWithPeer("random_spd_quadratic_40d", VectorXd::Zero(n), quadratic, x_star, 1e-4, 1e-10,
                  1e-7);
}
