#include "planner/traj/analytic_obstacles.hpp"

#include <algorithm>
#include <cmath>

namespace gpa::traj {

DistanceSample signedDistance(const Sphere& s, const Eigen::Vector3d& p, double t) {
  DistanceSample out;
  const Eigen::Vector3d d = p - (s.center + s.velocity * t);
  const double n = d.norm();
  out.gradient = n > 1e-12 ? Eigen::Vector3d(d / n) : Eigen::Vector3d::UnitZ();
  out.distance = n - s.radius;
  out.rate = -out.gradient.dot(s.velocity);  // the surface approaches at the velocity
  return out;
}

DistanceSample signedDistance(const VerticalCylinder& c, const Eigen::Vector3d& p) {
  // 2-D signed distance in (radial, vertical): w = (r - R, slab distance).
  DistanceSample out;
  const Eigen::Vector2d d = p.head<2>() - c.center;
  const double r = d.norm();
  const Eigen::Vector3d radial =
      r > 1e-12 ? Eigen::Vector3d(d.x() / r, d.y() / r, 0.0) : Eigen::Vector3d::UnitX();
  const double half = 0.5 * (c.z_max - c.z_min);
  const double mid = 0.5 * (c.z_max + c.z_min);
  const double wz = std::abs(p.z() - mid) - half;
  const Eigen::Vector3d vertical(0.0, 0.0, p.z() >= mid ? 1.0 : -1.0);
  const double wr = r - c.radius;
  if (wr > 0.0 && wz > 0.0) {  // beyond the rim: distance to the circular edge
    const double n = std::hypot(wr, wz);
    out.distance = n;
    out.gradient = (wr * radial + wz * vertical) / n;
  } else if (wr >= wz) {  // beside the mantle (or inside, nearest the mantle)
    out.distance = wr;
    out.gradient = radial;
  } else {  // above or below a cap (or inside, nearest a cap)
    out.distance = wz;
    out.gradient = vertical;
  }
  return out;
}

DistanceSample signedDistance(const Box& b, const Eigen::Vector3d& p) {
  DistanceSample out;
  const Eigen::Vector3d center = 0.5 * (b.min + b.max);
  const Eigen::Vector3d half = 0.5 * (b.max - b.min);
  const Eigen::Vector3d rel = p - center;
  const Eigen::Vector3d sign = rel.unaryExpr([](double v) { return v >= 0.0 ? 1.0 : -1.0; });
  const Eigen::Vector3d q = rel.cwiseAbs() - half;
  const Eigen::Vector3d outside = q.cwiseMax(0.0);
  const double n = outside.norm();
  if (n > 0.0) {
    out.distance = n;
    out.gradient = sign.cwiseProduct(outside) / n;
  } else {  // inside: the nearest face
    int axis = 0;
    out.distance = q.maxCoeff(&axis);
    out.gradient = Eigen::Vector3d::Zero();
    out.gradient(axis) = sign(axis);
  }
  return out;
}

DistanceSample AnalyticDistanceField::evaluate(const Eigen::Vector3d& p, double t) const {
  DistanceSample best;
  best.distance = kEmptyDistance;
  auto keep = [&best](const DistanceSample& s) {
    if (s.distance < best.distance) best = s;
  };
  for (const Sphere& s : spheres) keep(signedDistance(s, p, t));
  for (const VerticalCylinder& c : cylinders) keep(signedDistance(c, p));
  for (const Box& b : boxes) keep(signedDistance(b, p));
  return best;
}

bool AnalyticDistanceField::timeVarying() const {
  return std::any_of(spheres.begin(), spheres.end(),
                     [](const Sphere& s) { return !s.velocity.isZero(); });
}

}  // namespace gpa::traj
