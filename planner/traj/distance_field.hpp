// The planner's view of obstacles: a signed distance to the nearest obstacle surface (positive
// outside, negative inside) and its gradient. J_c (collision) and J_vis (visibility, where it is
// the paper's Xi, Eqs. 4-5) read the world only through this interface; the map's ESDF
// (map::Esdf) implements it, and analytic_obstacles.hpp gives exact fields for tests and
// hand-written cases.
#pragma once

#include <Eigen/Core>

namespace gpa::traj {

// The distance reported where no obstacle is known at all (an empty world, no field).
inline constexpr double kFreeSpaceDistance = 1e3;

struct DistanceSample {
  double distance = 0.0;                               // signed, metres
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  // d distance / d p
  double rate = 0.0;      // d distance / d t at fixed p (moving obstacles), 1/s * m
  bool in_domain = true;  // false: p lies outside the field's window; distance is then the
                          // field's documented out-of-domain value, never a stale number
};

class DistanceField {
 public:
  virtual ~DistanceField() = default;
  // Distance at point p and absolute trajectory time t (seconds from the start of the plan).
  virtual DistanceSample evaluate(const Eigen::Vector3d& p, double t) const = 0;
  // True if evaluate depends on t; the optimiser then pushes d/dt onto all earlier durations.
  virtual bool timeVarying() const { return false; }
};

}  // namespace gpa::traj
