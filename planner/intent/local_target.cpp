#include "planner/intent/local_target.hpp"

#include <algorithm>
#include <cmath>

namespace gpa::intent {

std::string validate(const LocalTargetConfig& c) {
  if (!(std::isfinite(c.perception_range) && c.perception_range > 0.0))
    return "perception_range: must be positive";
  if (!(std::isfinite(c.standoff) && c.standoff >= 0.0)) return "standoff: must not be negative";
  if (!(std::isfinite(c.min_range) && c.min_range >= 0.0 && c.min_range <= c.perception_range)) {
    return "min_range: must lie in [0, perception_range]";
  }
  if (!(std::isfinite(c.clearance) && c.clearance >= 0.0)) return "clearance: must not be negative";
  if (!(std::isfinite(c.surface_distance) && c.surface_distance >= 0.0))
    return "surface_distance: must not be negative";
  if (!(std::isfinite(c.step) && c.step > 0.0)) return "step: must be positive";
  if (!(std::isfinite(c.max_shift) && c.max_shift >= 0.0)) return "max_shift: must not be negative";
  if (!(std::isfinite(c.pass_shift) && c.pass_shift >= 0.0))
    return "pass_shift: must not be negative";
  if (!(std::isfinite(c.pass_clearance) && c.pass_clearance >= 0.0))
    return "pass_clearance: must not be negative";
  return {};
}

namespace {

// Whether the obstacle the ray meets at range r ends within pass_shift to the left or right of
// the ray: some point that far aside, at the same range, keeps pass_clearance. Only sideways (a
// floor or a ceiling met by the ray is never passed; neither is a wall).
bool passable(const Ray3& ray, double r, const LocalTargetConfig& c,
              const traj::DistanceField& field) {
  if (c.pass_shift <= 0.0) return false;
  Eigen::Vector3d side = ray.direction.cross(Eigen::Vector3d::UnitZ());
  if (side.norm() < 1e-6) return false;  // looking straight up or down: no left or right
  side.normalize();
  const Eigen::Vector3d p = ray.origin + r * ray.direction;
  for (double w = c.step; w <= c.pass_shift + 1e-9; w += c.step) {
    if (field.evaluate(p + w * side, 0.0).distance >= c.pass_clearance) return true;
    if (field.evaluate(p - w * side, 0.0).distance >= c.pass_clearance) return true;
  }
  return false;
}

}  // namespace

LocalTarget localTarget(const Ray3& ray, std::optional<double> surface_range,
                        const LocalTargetConfig& c, const traj::DistanceField* field) {
  LocalTarget t;
  double range = c.perception_range;
  double free_range = c.perception_range;  // where the free ray ends (v)
  auto aimed = [&]() -> LocalTarget& {
    t.visibility_range = free_range;
    t.visibility_point = ray.origin + free_range * ray.direction;
    return t;
  };
  if (surface_range && *surface_range - c.standoff < range) {
    if (field && passable(ray, *surface_range, c, *field)) {
      ++t.passed;
    } else {
      range = std::max(c.min_range, *surface_range - c.standoff);
      free_range = std::min(free_range, *surface_range);
      t.moved = true;
    }
  }
  if (field) {
    // The first surface of the map along the ray that stops it, if it comes before the depth
    // image's (a narrow obstacle is passed: the march goes on behind it).
    for (double r = c.min_range; r <= range; r += c.step) {
      if (field->evaluate(ray.origin + r * ray.direction, 0.0).distance >= c.surface_distance)
        continue;
      if (passable(ray, r, c, *field)) {
        ++t.passed;
        while (r <= range &&
               field->evaluate(ray.origin + r * ray.direction, 0.0).distance < c.surface_distance)
          r += c.step;
        continue;
      }
      range = std::max(c.min_range, r - c.standoff);
      free_range = std::min(free_range, r);
      t.moved = true;
      break;
    }
    // Back along the ray until the point keeps the clearance from every obstacle of the map.
    const double start = range;
    while (field->evaluate(ray.origin + range * ray.direction, 0.0).distance < c.clearance) {
      if (range - c.step < c.min_range) {
        t.clear = false;
        range = std::min(start, c.min_range);
        break;
      }
      range -= c.step;
    }
    t.moved = t.moved || range < start;
    if (!t.clear && c.max_shift > 0.0) {
      // The ray grazes an obstacle all along (a gap seen a little off its centre): the nearest
      // clear point to the standoff point, on shells of growing radius in 26 directions.
      const Eigen::Vector3d centre = ray.origin + start * ray.direction;
      for (double radius = c.step; radius <= c.max_shift + 1e-9 && !t.clear; radius += c.step) {
        double best = -1.0;
        Eigen::Vector3d best_point = centre;
        for (int dz = -1; dz <= 1; ++dz)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) {
              if (dx == 0 && dy == 0 && dz == 0) continue;
              const Eigen::Vector3d p = centre + radius * Eigen::Vector3d(dx, dy, dz).normalized();
              const double d = field->evaluate(p, 0.0).distance;
              if (d >= c.clearance && d > best && (p - ray.origin).norm() >= c.min_range) {
                best = d;
                best_point = p;
              }
            }
        if (best >= 0.0) {
          t.clear = t.shifted = t.moved = true;
          t.point = best_point;
          t.range = (best_point - ray.origin).dot(ray.direction);
          return aimed();
        }
      }
    }
  }
  t.range = range;
  t.point = ray.origin + range * ray.direction;
  return aimed();
}

}  // namespace gpa::intent
