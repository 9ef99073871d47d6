#include "planner/geometry/camera.hpp"

#include <cmath>

namespace gpa::geometry {

std::string validate(const PinholeIntrinsics& k) {
  if (k.width <= 0) return "width: must be positive";
  if (k.height <= 0) return "height: must be positive";
  if (!(std::isfinite(k.fx) && k.fx > 0.0)) return "fx: must be positive";
  if (!(std::isfinite(k.fy) && k.fy > 0.0)) return "fy: must be positive";
  if (!std::isfinite(k.cx)) return "cx: not a finite number";
  if (!std::isfinite(k.cy)) return "cy: not a finite number";
  return {};
}

std::string validate(const Pose& pose) {
  if (!pose.position.allFinite()) return "p: not a finite position";
  if (!pose.orientation.coeffs().allFinite()) return "q: not a finite quaternion";
  if (std::abs(pose.orientation.norm() - 1.0) > 1e-6) return "q: not a unit quaternion";
  return {};
}

}  // namespace gpa::geometry
