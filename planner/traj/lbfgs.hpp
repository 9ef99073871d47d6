// Limited-memory BFGS with the Lewis-Overton line search (Lewis & Overton, "Nonsmooth
// optimization via quasi-Newton methods", Math. Programming 2013), the solver the paper uses
// (Sec. V-C). Written here: no packaged library offers this line search.
//
// The line search only brackets and bisects (no interpolation), so it needs nothing beyond a
// continuous, piecewise-smooth cost: hinge penalties and terms that switch on mid-solve are fine.
// Every accepted step satisfies the weak Wolfe conditions, which keeps s'y > 0 and hence the
// inverse-Hessian approximation positive definite; a Li-Fukushima cautious update further skips
// pairs with negligible curvature.
//
// Semantics follow LBFGS-Lite 2.x (GCOPTER's solver), with two deliberate differences: while no
// correction pair is stored (first iteration, or every pair so far rejected) the direction is
// steepest descent with first trial 1/||g||; and a step that reaches a step_bound cap while
// passing Armijo is accepted instead of failing the line search (see Callbacks::step_bound).
// On truly nonsmooth costs (|x| kinks) limited memory converges slowly and may stop on
// kLineSearchFailed near the minimiser; that status then means "stalled", not "diverged".
#pragma once

#include <Eigen/Core>
#include <functional>

namespace gpa::traj::lbfgs {

struct Parameters {
  // m: number of correction pairs (s, y) kept. Must be >= 1. Default 8.
  int memory = 8;
  // Gradient test: stop with kGradientTolerance when ||g||_inf / max(1, ||x||_inf) < g_epsilon.
  // 0 disables the test (an exactly zero gradient still stops). Must be >= 0. Default 1e-5.
  double g_epsilon = 1e-5;
  // Distance, in iterations, of the relative-decrease test. 0 disables it. Default 3.
  int past = 3;
  // Relative-decrease test: stop with kRelativeDecrease when
  // (f_{k-past} - f_k) / max(1, |f_k|) < delta. Must be >= 0. Default 1e-6.
  double delta = 1e-6;
  // Maximum number of iterations (accepted steps); 0 = unlimited. Default 0.
  int max_iterations = 0;
  // Maximum number of trial steps (objective evaluations) per line search. >= 1. Default 64.
  int max_linesearch = 64;
  // Smallest and largest step length the line search may try; 0 < min_step < max_step < inf.
  // The largest (max_step, or the step_bound callback's value if smaller) is tried at most once.
  double min_step = 1e-20, max_step = 1e20;
  // c1 of the Armijo (sufficient decrease) condition f(x+td) <= f(x) + c1 t g'd. Default 1e-4.
  double f_dec_coeff = 1e-4;
  // c2 of the weak Wolfe (curvature) condition g(x+td)'d >= c2 g'd; 0 < c1 < c2 < 1. Default 0.9.
  double s_curv_coeff = 0.9;
  // Li-Fukushima cautious update: the pair (s, y) is stored only if
  // s'y > cautious_factor * ||s||^2 * ||g_prev||_2, g_prev being the gradient where the step
  // started. Must be >= 0. Default 1e-6.
  double cautious_factor = 1e-6;
  // The line search gives up when its bracket [lo, hi] has relative width (hi - lo) / hi below
  // this; must lie in (0, 1). Default 1e-16.
  double machine_prec = 1e-16;
};

enum class Status {
  kGradientTolerance,  // gradient test met (converged)
  kRelativeDecrease,   // relative-decrease test met (converged)
  kMaxIterations,      // max_iterations reached
  kCancelled,          // the progress callback returned false
  kLineSearchFailed,   // no acceptable step: trials exhausted, bracket collapsed, step limits
  kInvalidParameters,  // Parameters out of range, empty x or no objective; nothing evaluated
  kNonFiniteStart,     // x, f(x) or the gradient at the start is NaN/Inf
};

struct Result {
  Status status;
  double cost;      // f at the returned x (NaN if the start could not be evaluated)
  int iterations;   // accepted steps
  int evaluations;  // objective calls, including the one at the start
};

// Short snake_case name, e.g. "line_search_failed".
const char* toString(Status status);
// True for kGradientTolerance and kRelativeDecrease.
bool isConverged(Status status);

// Returns f(x) and writes the gradient into grad, which arrives sized to x.size() and must keep
// that size. A NaN/Inf value or gradient at a trial point is treated as "too far" (the line
// search shrinks the step).
using Objective = std::function<double(const Eigen::VectorXd& x, Eigen::VectorXd& grad)>;

struct Callbacks {
  // Optional: largest allowed step length along d from x, queried once per line search. The line
  // search never tries a longer step; the first trial is halved until it fits. If the bound is
  // below max_step and the step at the bound passes Armijo but not the curvature condition, that
  // step is accepted (the bound, not the line search, limits progress). A value below min_step
  // (or NaN) makes the line search fail.
  std::function<double(const Eigen::VectorXd& x, const Eigen::VectorXd& d)> step_bound;
  // Optional: called after each accepted step with the new point, its cost and the number of
  // iterations completed so far (1, 2, ...), before the stopping tests; return false to cancel
  // (Status::kCancelled, x stays at the new point).
  std::function<bool(const Eigen::VectorXd& x, double f, int iteration)> progress;
};

// Minimises f from x. On return x holds the best point found: the last accepted iterate (on
// kLineSearchFailed, the point before the failed line search). All buffers are allocated once
// before the first evaluation; the iteration loop does not allocate.
[[nodiscard]] Result minimize(Eigen::VectorXd& x, const Objective& f, const Parameters& p = {},
                              const Callbacks& cb = {});

}  // namespace gpa::traj::lbfgs
