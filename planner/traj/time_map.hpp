// The C2 map between an unconstrained "virtual time" tau and a duration T > 0 (as in GCOPTER and
// EGO-Planner-v2): T(tau) = tau^2/2 + tau + 1 for tau > 0 and 1 / (tau^2/2 - tau + 1) for
// tau <= 0. It is C2 at tau = 0 (T = 1, T' = 1, T'' = 1 from both sides), tends to 0 like 2/tau^2
// and grows like tau^2/2, so its gradient never explodes the way e^tau does.
#pragma once

#include <cmath>

namespace gpa::traj {

inline double durationFromTau(double tau) {
  if (tau > 0.0) return (0.5 * tau + 1.0) * tau + 1.0;
  const double den = (0.5 * tau - 1.0) * tau + 1.0;
  return 1.0 / den;
}

// Inverse of durationFromTau, for T > 0.
inline double tauFromDuration(double T) {
  if (T > 1.0) return std::sqrt(2.0 * T - 1.0) - 1.0;
  return 1.0 - std::sqrt(2.0 / T - 1.0);
}

// dT/dtau.
inline double durationDerivative(double tau) {
  if (tau > 0.0) return tau + 1.0;
  const double den = (0.5 * tau - 1.0) * tau + 1.0;
  return (1.0 - tau) / (den * den);
}

}  // namespace gpa::traj
