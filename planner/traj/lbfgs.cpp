#include "planner/traj/lbfgs.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gpa::traj::lbfgs {

const char* toString(Status status) {
  switch (status) {
    case Status::kGradientTolerance:
      return "gradient_tolerance";
    case Status::kRelativeDecrease:
      return "relative_decrease";
    case Status::kMaxIterations:
      return "max_iterations";
    case Status::kCancelled:
      return "cancelled";
    case Status::kLineSearchFailed:
      return "line_search_failed";
    case Status::kInvalidParameters:
      return "invalid_parameters";
    case Status::kNonFiniteStart:
      return "non_finite_start";
  }
  return "unknown";
}

bool isConverged(Status status) {
  return status == Status::kGradientTolerance || status == Status::kRelativeDecrease;
}

namespace {

bool finiteNonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

bool validParameters(const Parameters& p) {
  // Written so that NaN fields fail every comparison and are rejected.
  return p.memory >= 1 && finiteNonNegative(p.g_epsilon) && p.past >= 0 &&
         finiteNonNegative(p.delta) && p.max_iterations >= 0 && p.max_linesearch >= 1 &&
         p.min_step > 0.0 && std::isfinite(p.max_step) && p.min_step < p.max_step &&
         p.f_dec_coeff > 0.0 && p.f_dec_coeff < p.s_curv_coeff && p.s_curv_coeff < 1.0 &&
         finiteNonNegative(p.cautious_factor) && p.machine_prec > 0.0 && p.machine_prec < 1.0;
}

// The m most recent correction pairs in a ring buffer, and the two-loop recursion
// (Nocedal & Wright, Alg. 7.4) applying the L-BFGS inverse-Hessian approximation.
class CorrectionMemory {
 public:
  CorrectionMemory(Eigen::Index n, int m) : s_(n, m), y_(n, m), rho_(m), alpha_(m), m_(m) {}

  int size() const { return count_; }
  void clear() { count_ = 0; }

  // Stores s = x_new - x_old and y = g_new - g_old, overwriting the oldest pair when full.
  // Returns false (nothing stored) if the cautious test rejects the pair.
  bool push(const Eigen::VectorXd& x_new, const Eigen::VectorXd& x_old,
            const Eigen::VectorXd& g_new, const Eigen::VectorXd& g_old, double cautious_factor) {
    // Evaluated lazily, without writing: a rejected pair must not overwrite the oldest one.
    const double sy = (x_new - x_old).dot(g_new - g_old);
    const double ss = (x_new - x_old).squaredNorm();
    const double yy = (g_new - g_old).squaredNorm();
    // Li-Fukushima cautious update: skip pairs whose curvature s'y is negligible relative to
    // ||s||^2 ||g_prev||. Weak Wolfe already guarantees s'y > 0 (Lewis & Overton 2013);
    // this also guards against near-zero curvature at kinks of a nonsmooth cost.
    if (!(sy > cautious_factor * ss * g_old.norm()) || !(yy > 0.0) || !std::isfinite(sy) ||
        !std::isfinite(yy)) {
      return false;
    }
    const int slot = (head_ + count_) % m_;
    s_.col(slot).noalias() = x_new - x_old;
    y_.col(slot).noalias() = g_new - g_old;
    rho_[slot] = 1.0 / sy;
    gamma_ = sy / yy;  // H0 = (s'y / y'y) I from the newest pair
    if (count_ < m_) {
      ++count_;
    } else {
      head_ = (head_ + 1) % m_;
    }
    return true;
  }

  // d = -H g by the two-loop recursion; requires size() > 0.
  void direction(const Eigen::VectorXd& g, Eigen::VectorXd& d) {
    d = -g;
    for (int k = count_ - 1; k >= 0; --k) {  // newest to oldest
      const int i = (head_ + k) % m_;
      alpha_[i] = rho_[i] * s_.col(i).dot(d);
      d.noalias() -= alpha_[i] * y_.col(i);
    }
    d *= gamma_;
    for (int k = 0; k < count_; ++k) {  // oldest to newest
      const int i = (head_ + k) % m_;
      const double beta = rho_[i] * y_.col(i).dot(d);
      d.noalias() += (alpha_[i] - beta) * s_.col(i);
    }
  }

 private:
  Eigen::MatrixXd s_, y_;
  Eigen::VectorXd rho_, alpha_;
  int m_;
  int head_ = 0;  // slot of the oldest pair
  int count_ = 0;
  double gamma_ = 1.0;
};

}  // namespace

Result minimize(Eigen::VectorXd& x, const Objective& f, const Parameters& p, const Callbacks& cb) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Result result{Status::kInvalidParameters, nan, 0, 0};
  const Eigen::Index n = x.size();
  if (!validParameters(p) || n == 0 || !f) return result;
  if (!x.allFinite()) {
    result.status = Status::kNonFiniteStart;
    return result;
  }

  // Every buffer is allocated here, once; the loop below only writes into them.
  Eigen::VectorXd g(n), x_prev(n), g_prev(n), d(n);
  CorrectionMemory memory(n, p.memory);
  Eigen::VectorXd past_costs(std::max(p.past, 1));  // ring buffer of f_k, k mod past

  double fx = f(x, g);
  ++result.evaluations;
  result.cost = fx;
  if (!std::isfinite(fx) || g.size() != n || !g.allFinite()) {
    result.status = Status::kNonFiniteStart;
    return result;
  }

  // Stopping test on the gradient. An exactly zero gradient always stops: no direction exists.
  const auto gradientConverged = [&]() {
    const double g_inf = g.lpNorm<Eigen::Infinity>();
    return g_inf == 0.0 || g_inf / std::max(1.0, x.lpNorm<Eigen::Infinity>()) < p.g_epsilon;
  };
  if (gradientConverged()) {
    result.status = Status::kGradientTolerance;
    return result;
  }
  past_costs[0] = fx;

  int k = 0;  // completed iterations
  while (true) {
    // Search direction: steepest descent with step 1/||g|| while no curvature pair is stored
    // (always on the first iteration), otherwise the L-BFGS direction with unit step.
    double step = 1.0;
    double dg0 = 0.0;
    if (memory.size() > 0) {
      memory.direction(g, d);
      dg0 = g.dot(d);
    }
    if (memory.size() == 0 || !(dg0 < 0.0) || !std::isfinite(dg0)) {
      // Rounding can in principle spoil descent; restart from steepest descent then.
      memory.clear();
      d = -g;
      dg0 = -g.squaredNorm();
      step = 1.0 / std::sqrt(-dg0);
    }

    // Largest step allowed in this line search; the first trial is halved until it fits.
    double step_max = p.max_step;
    bool failed = false;
    if (cb.step_bound) {
      const double bound = cb.step_bound(x, d);
      failed = !(bound >= p.min_step);  // also catches a NaN bound
      if (bound < step_max) step_max = bound;
    }
    const bool capped = step_max < p.max_step;
    while (!failed && step > step_max) step *= 0.5;
    failed = failed || !(step >= p.min_step);

    // Lewis & Overton (2013): bracketing line search for the weak Wolfe conditions.
    // [lo, hi] brackets the acceptable steps: Armijo failing shrinks hi, the curvature condition
    // failing raises lo; bisect once hi is finite, otherwise double. No interpolation, so only
    // continuity of f is relied on.
    x_prev = x;
    g_prev = g;
    const double f_prev = fx;
    double lo = 0.0;
    double hi = step_max;
    bool bracketed = false;
    bool max_tried = step >= step_max;
    bool accepted = false;
    for (int trial = 0; !failed && trial < p.max_linesearch; ++trial) {
      x = x_prev + step * d;
      fx = f(x, g);
      ++result.evaluations;
      const double dg = g.dot(d);  // non-finite if any gradient entry is
      if (!std::isfinite(fx) || !std::isfinite(dg) || fx > f_prev + p.f_dec_coeff * step * dg0) {
        // Armijo (sufficient decrease) fails, or the cost is not defined here: too far.
        hi = step;
        bracketed = true;
      } else if (dg < p.s_curv_coeff * dg0) {
        // Weak Wolfe curvature fails: the slope is still steep, the step is too short.
        lo = step;
        if (capped && step >= step_max) {
          // The step_bound callback forbids longer steps: take the longest allowed one, which
          // does satisfy Armijo. s'y may then be small; the cautious update filters the pair.
          accepted = true;
          break;
        }
      } else {
        accepted = true;
        break;
      }
      if (bracketed) {
        if (hi - lo < p.machine_prec * hi) break;  // bracket collapsed
        step = 0.5 * (lo + hi);
      } else {
        step *= 2.0;
      }
      if (step < p.min_step) break;
      if (step >= step_max) {
        if (max_tried) break;  // the largest step is tried only once
        max_tried = true;
        step = step_max;
      }
    }
    if (!accepted) {
      x = x_prev;
      g = g_prev;
      fx = f_prev;
      result.status = Status::kLineSearchFailed;
      break;
    }
    ++k;
    result.iterations = k;
    result.cost = fx;

    if (cb.progress && !cb.progress(x, fx, k)) {
      result.status = Status::kCancelled;
      break;
    }
    if (gradientConverged()) {
      result.status = Status::kGradientTolerance;
      break;
    }
    if (p.past > 0) {
      const int slot = k % p.past;
      if (k >= p.past && (past_costs[slot] - fx) / std::max(1.0, std::abs(fx)) < p.delta) {
        result.status = Status::kRelativeDecrease;
        break;
      }
      past_costs[slot] = fx;
    }
    if (p.max_iterations > 0 && k >= p.max_iterations) {
      result.status = Status::kMaxIterations;
      break;
    }

    memory.push(x, x_prev, g, g_prev, p.cautious_factor);
  }
  result.cost = fx;
  return result;
}

}  // namespace gpa::traj::lbfgs
