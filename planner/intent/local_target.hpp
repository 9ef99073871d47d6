// The local target (paper Sec. IV): the point on the intent ray (the filtered gaze ray from the
// FPV camera, or the RC direction) at the maximum reliable perception range. Where the ray meets
// a measured surface before that range, or passes too near an obstacle of the map, the target
// moves back along the ray, off the obstacle: the drone flies toward what the operator looks at
// and stops short of it, on the same side of everything else. (The authors' code searches a
// 5 x 5 x 5 fan of other directions instead, which can change the intended topology.)
// Except a narrow obstacle: with a map, a surface whose obstacle ends within pass_shift to the
// left or right of the ray, with room for the drone (a pillar, a tree, a ring's rim) does not stop
// the ray. The paper's target always lies at the perception range, and its topological path takes
// the drone past what the gaze rests on; a gaze about 1 degree off a far gap lands on the thin tree
// in front of it as often as not, and stopping there would halt the drone in every forest.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "planner/intent/gaze_registration.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::intent {

struct LocalTargetConfig {
  double perception_range = 4.5;  // m along the ray (the paper's maximum reliable range)
  double standoff = 0.8;          // m kept in front of a surface the ray meets
  double min_range = 0.5;         // m; a blocked ray never brings the target closer than this
  double clearance = 0.4;         // m; with a map, the target keeps this distance from obstacles
                                  // (drone radius 0.2 + J_c's margin 0.1 + 0.1 to spare)
  double surface_distance = 0.1;  // m; with a map, a ray point this near an obstacle meets its
                                  // surface (one voxel of the default grid)
  double step = 0.05;             // m, the march along the ray and the walk back
  double max_shift = 0.6;         // m; when no point of the ray keeps the clearance, the nearest
                                  // point within this of the ray's standoff point that does
                                  // (0: none; the target then stays at min_range, not clear)
  double pass_shift = 1.0;        // m; with a map, a surface the ray meets is passed when a point
                                  // this far (or less) to its left or right keeps pass_clearance:
                                  // obstacles up to about 1.2 m across, a tree or two side by side
                                  // (0: every surface stops it; at 0.6 m 9-14 % of the forest's
                                  // replans stopped within 2.5 m, at 1 m 9 %: 1.34 -> 1.37 m/s)
  double pass_clearance = 0.3;    // m: room for the drone beside it (radius 0.2 + J_c's margin 0.1)
};

// Empty when valid, else what is wrong ("standoff: must not be negative").
std::string validate(const LocalTargetConfig& config);

struct LocalTarget {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // world frame
  double range = 0.0;                               // m along the ray
  bool moved = false;    // moved back from the perception range (the ray was blocked)
  bool clear = true;     // false: no point of the ray beyond min_range, and none within
                         // max_shift of it, keeps the clearance
  bool shifted = false;  // moved off the ray to a clear point (the ray grazes an obstacle)
  int passed = 0;        // narrow obstacles the ray met and was let through (pass_shift)
  // The visibility target v of Eq. 3 (what the gaze asks to see): the point on the free ray at
  // the perception range, or where a surface that stops the ray begins (never moved back by
  // standoff or clearance, never off the ray). It is the trajectory's end only on a free ray.
  Eigen::Vector3d visibility_point = Eigen::Vector3d::Zero();
  double visibility_range = 0.0;  // m along the ray
};

// `surface_range`: where the ray meets the measured surface (surfaceAlongRay), if it does.
// `field`: the map's distance field, or none; where the ray meets a surface of the map first,
// that surface stops it the same way.
LocalTarget localTarget(const Ray3& ray, std::optional<double> surface_range,
                        const LocalTargetConfig& config,
                        const traj::DistanceField* field = nullptr);

}  // namespace gpa::intent
