// Ground-truth depth images of analytic worlds (spheres, vertical cylinders, boxes), by exact
// ray-primitive intersection per pixel: the independent truth for the mapping, intent and runtime
// tests and for the simulator's renderer. Depth is along the optical axis, 0 where the ray meets
// nothing within max_depth.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/traj/analytic_obstacles.hpp"

namespace gpa::test {

namespace detail {
constexpr double kNoHit = std::numeric_limits<double>::infinity();

// Smallest t > 0 with |o + t d - c| = r.
inline double hitSphere(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const traj::Sphere& s) {
  const Eigen::Vector3d oc = o - s.center;
  const double a = d.squaredNorm(), b = oc.dot(d), c = oc.squaredNorm() - s.radius * s.radius;
  const double disc = b * b - a * c;
  if (disc < 0.0) return kNoHit;
  const double sq = std::sqrt(disc);
  const double t0 = (-b - sq) / a, t1 = (-b + sq) / a;
  if (t0 > 0.0) return t0;
  return t1 > 0.0 ? t1 : kNoHit;
}

inline double hitBox(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& lo,
                     const Eigen::Vector3d& hi) {
  double t0 = 0.0, t1 = kNoHit;
  for (int a = 0; a < 3; ++a) {
    if (d(a) == 0.0) {
      if (o(a) < lo(a) || o(a) > hi(a)) return kNoHit;
      continue;
    }
    double ta = (lo(a) - o(a)) / d(a), tb = (hi(a) - o(a)) / d(a);
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return kNoHit;
  }
  return t0 > 0.0 ? t0 : kNoHit;  // a camera inside a box sees nothing of it
}

inline double hitCylinder(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                          const traj::VerticalCylinder& c) {
  double best = kNoHit;
  // side
  const Eigen::Vector2d oc = o.head<2>() - c.center, dx = d.head<2>();
  const double a = dx.squaredNorm();
  if (a > 0.0) {
    const double b = oc.dot(dx), cc = oc.squaredNorm() - c.radius * c.radius;
    const double disc = b * b - a * cc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      for (double t : {(-b - sq) / a, (-b + sq) / a}) {
        const double z = o.z() + t * d.z();
        if (t > 0.0 && z >= c.z_min && z <= c.z_max) best = std::min(best, t);
      }
    }
  }
  // caps
  if (d.z() != 0.0) {
    for (double zc : {c.z_min, c.z_max}) {
      const double t = (zc - o.z()) / d.z();
      if (t > 0.0 && (o.head<2>() + t * dx - c.center).squaredNorm() <= c.radius * c.radius)
        best = std::min(best, t);
    }
  }
  return best;
}
}  // namespace detail

// Distance t along o + t d to the first surface of the world (d need not be unit).
inline double firstHit(const traj::AnalyticDistanceField& world, const Eigen::Vector3d& o,
                       const Eigen::Vector3d& d) {
  double t = detail::kNoHit;
  for (const auto& s : world.spheres) t = std::min(t, detail::hitSphere(o, d, s));
  for (const auto& c : world.cylinders) t = std::min(t, detail::hitCylinder(o, d, c));
  for (const auto& b : world.boxes) t = std::min(t, detail::hitBox(o, d, b.min, b.max));
  return t;
}

inline geometry::DepthImage renderDepth(const traj::AnalyticDistanceField& world,
                                        const geometry::CameraModel& camera,
                                        const geometry::Pose& pose, double max_depth = 20.0) {
  const auto& k = camera.intrinsics;
  geometry::DepthImage img(k.width, k.height);
  const Eigen::Isometry3d wc = pose.worldFromBody() * camera.body_from_camera;
  const Eigen::Vector3d o = wc.translation();
  for (int v = 0; v < k.height; ++v) {
    for (int u = 0; u < k.width; ++u) {
      // ray with unit optical-axis component: t is the depth
      const Eigen::Vector3d d =
          wc.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double t = firstHit(world, o, d);
      img.at(u, v) = t <= max_depth ? static_cast<float>(t) : 0.0f;
    }
  }
  return img;
}

}  // namespace gpa::test
