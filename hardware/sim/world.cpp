#include "hardware/sim/world.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gpa::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTiny = 1e-300;  // direction components below this count as zero

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
using Compiled = World::Compiled;

double sgn(double v) { return v >= 0.0 ? 1.0 : -1.0; }

// Signed distance of the centred box with half extents `half` (exact), gradient in g.
template <int N>
double boxSdf(const Eigen::Matrix<double, N, 1>& q, const Eigen::Matrix<double, N, 1>& half,
              Eigen::Matrix<double, N, 1>& g) {
  const Eigen::Matrix<double, N, 1> d = q.cwiseAbs() - half;
  const Eigen::Matrix<double, N, 1> o = d.cwiseMax(0.0);
  const double n = o.norm();
  if (n > 0.0) {
    for (int k = 0; k < N; ++k) g(k) = sgn(q(k)) * o(k) / n;
    return n;
  }
  int axis = 0;
  const double m = d.maxCoeff(&axis);
  g.setZero();
  g(axis) = sgn(q(axis));
  return m;
}

// Signed distance of an off-centre local box [lo, hi].
double aabbSdf(const Vec3& q, const Aabb& b, Vec3& g) {
  return boxSdf<3>(Vec3(q - 0.5 * (b.min + b.max)), Vec3(0.5 * (b.max - b.min)), g);
}

// Combine a 2-D (cross-section) distance with a slab along an extrusion axis:
// w = (d2, |h| - half), exact when d2 is exact (the cylinder, the gate's frame).
double extrude(double d2, const Vec3& g2, double wz, const Vec3& gz, Vec3& g) {
  if (d2 > 0.0 && wz > 0.0) {
    const double n = std::hypot(d2, wz);
    g = (d2 * g2 + wz * gz) / n;
    return n;
  }
  if (d2 >= wz) {
    g = g2;
    return d2;
  }
  g = gz;
  return wz;
}

// World <-> yawed local frame (x forward, y left, z up).
Vec3 toLocal(const Compiled& c, const Vec3& v) {
  return Vec3(c.c * v.x() + c.s * v.y(), -c.s * v.x() + c.c * v.y(), v.z());
}
Vec3 toWorld(const Compiled& c, const Vec3& v) {
  return Vec3(c.c * v.x() - c.s * v.y(), c.s * v.x() + c.c * v.y(), v.z());
}

double torusSdf(const Compiled& c, const Vec3& p, Vec3& g) {
  const Vec3 q = p - c.center;
  const double a = q.dot(c.axis);
  const Vec3 radial = q - a * c.axis;
  const double rho = radial.norm();
  const Vec3 e = rho > 1e-12 ? Vec3(radial / rho) : Vec3(c.axis.unitOrthogonal());
  const double wr = rho - c.major;
  const double len = std::hypot(wr, a);
  g = len > 1e-12 ? Vec3((wr * e + a * c.axis) / len) : e;
  return len - c.minor;
}

double cylinderSdf(const Compiled& c, const Vec3& p, Vec3& g) {
  const Vec2 d = p.head<2>() - c.center.head<2>();
  const double r = d.norm();
  const Vec3 radial = r > 1e-12 ? Vec3(d.x() / r, d.y() / r, 0.0) : Vec3::UnitX();
  const double mid = 0.5 * (c.z_lo + c.z_hi);
  const double wz = std::abs(p.z() - mid) - 0.5 * (c.z_hi - c.z_lo);
  return extrude(r - c.major, radial, wz, Vec3(0.0, 0.0, sgn(p.z() - mid)), g);
}

double gateSdf(const Compiled& c, const Vec3& p, Vec3& g) {
  const Vec3 q = toLocal(c, p - c.center);
  const Vec2 q2(q.y(), q.z());
  Vec2 go, gi;
  const double d_outer = boxSdf<2>(q2, Vec2(c.wo, c.ho), go);
  const double d_inner = boxSdf<2>(q2, Vec2(c.wi, c.hi), gi);
  // The frame's cross-section: the outer rectangle minus the opening (exact, see header).
  const bool outer = d_outer >= -d_inner;
  const double d2 = outer ? d_outer : -d_inner;
  const Vec2 g2 = outer ? go : Vec2(-gi);
  Vec3 gl;
  double d = extrude(d2, Vec3(0.0, g2.x(), g2.y()), std::abs(q.x()) - c.hd,
                     Vec3(sgn(q.x()), 0.0, 0.0), gl);
  for (int k = 4; k < c.bars; ++k) {  // posts
    Vec3 gp;
    const double dp = aabbSdf(q, c.bar[static_cast<std::size_t>(k)], gp);
    if (dp < d) {
      d = dp;
      gl = gp;
    }
  }
  g = toWorld(c, gl);
  return d;
}

double compiledSdf(const Compiled& c, const Vec3& p, Vec3& g) {
  switch (c.kind) {
    case PrimitiveKind::kFloor: {
      return boxSdf<3>(Vec3(p - c.center), c.half, g);
    }
    case PrimitiveKind::kBox: {
      Vec3 gl;
      const double d = boxSdf<3>(toLocal(c, p - c.center), c.half, gl);
      g = toWorld(c, gl);
      return d;
    }
    case PrimitiveKind::kCylinder:
      return cylinderSdf(c, p, g);
    case PrimitiveKind::kRing:
      return torusSdf(c, p, g);
    case PrimitiveKind::kGate:
      return gateSdf(c, p, g);
  }
  return kInf;
}

// Slab test of the ray o + t d against the box [b.min, b.max]; on overlap, the parameter interval
// and the axis (and sign) of the entry face.
bool slab(const Vec3& o, const Vec3& d, const Aabb& b, double& t0, double& t1, int& axis) {
  t0 = -kInf;
  t1 = kInf;
  axis = -1;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(d(k)) < kTiny) {
      if (o(k) < b.min(k) || o(k) > b.max(k)) return false;
      continue;
    }
    const double inv = 1.0 / d(k);
    double a = (b.min(k) - o(k)) * inv;
    double c = (b.max(k) - o(k)) * inv;
    if (a > c) std::swap(a, c);
    if (a > t0) {
      t0 = a;
      axis = k;
    }
    t1 = std::min(t1, c);
    if (t0 > t1) return false;
  }
  return true;
}

// Cheap reject: does the ray (inverse direction inv) meet box b on [0, tmax]? Conservative where
// 0 * inf gives NaN (an origin on a face plane, parallel to it): that axis then does not cut.
bool boxOverlap(const Vec3& o, const Vec3& inv, const Aabb& b, double tmax) {
  double t0 = 0.0, t1 = tmax;
  for (int k = 0; k < 3; ++k) {
    double a = (b.min(k) - o(k)) * inv(k), c = (b.max(k) - o(k)) * inv(k);
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
  }
  return t0 <= t1;
}

// First hit of a local box on [0, tmax]: t and the local outward normal (entry face); an origin
// inside gives t = 0 and inside = true.
bool boxHit(const Vec3& o, const Vec3& d, const Aabb& b, double tmax, double& t, Vec3& n,
            bool& inside) {
  double t0, t1;
  int axis;
  if (!slab(o, d, b, t0, t1, axis) || t1 < 0.0 || t0 > tmax) return false;
  inside = t0 < 0.0 || axis < 0;
  t = inside ? 0.0 : t0;
  n.setZero();
  if (!inside) n(axis) = -sgn(d(axis));
  return true;
}

bool cylinderHit(const Compiled& c, const Vec3& o, const Vec3& d, double tmax, double& t, Vec3& n,
                 bool& inside) {
  const double ox = o.x() - c.center.x(), oy = o.y() - c.center.y();
  double t0 = -kInf, t1 = kInf;
  bool cap = false;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double cc = ox * ox + oy * oy - c.major * c.major;
  if (a < 1e-24) {
    if (cc > 0.0) return false;
  } else {
    const double b = 2.0 * (ox * d.x() + oy * d.y());
    const double disc = b * b - 4.0 * a * cc;
    if (disc < 0.0) return false;
    const double q = -0.5 * (b + sgn(b) * std::sqrt(disc));  // stable roots
    if (q == 0.0) {
      t0 = t1 = -b / (2.0 * a);
    } else {
      t0 = q / a;
      t1 = cc / q;
      if (t0 > t1) std::swap(t0, t1);
    }
  }
  if (std::abs(d.z()) < kTiny) {
    if (o.z() < c.z_lo || o.z() > c.z_hi) return false;
  } else {
    double z0 = (c.z_lo - o.z()) / d.z(), z1 = (c.z_hi - o.z()) / d.z();
    if (z0 > z1) std::swap(z0, z1);
    if (z0 > t0) {
      t0 = z0;
      cap = true;
    }
    t1 = std::min(t1, z1);
  }
  if (t0 > t1 || t1 < 0.0 || t0 > tmax) return false;
  inside = t0 < 0.0;
  t = inside ? 0.0 : t0;
  if (cap) {
    n = Vec3(0.0, 0.0, -sgn(d.z()));
  } else {
    const Vec2 r(ox + t * d.x(), oy + t * d.y());
    const double len = r.norm();
    n = len > 0.0 ? Vec3(r.x() / len, r.y() / len, 0.0) : Vec3(-d.x(), -d.y(), 0.0).normalized();
  }
  return true;
}

// A sign change of f on [lo, hi] (f(lo) and f(hi) of opposite signs or zero), to 1e-10.
template <class F>
double bisect(const F& f, double lo, double hi, double flo) {
  // The Illinois variant of regula falsi: the bracket always holds the sign change, and halving
  // the stale end's value keeps the convergence superlinear, where plain bisection to 1e-14 needs
  // 47 halvings (with it, root finding is most of a ring's ray-casting cost: a third of a racing
  // trial's time).
  double fhi = f(hi);
  if (fhi == 0.0) return hi;
  int side = 0;
  double last = lo;
  for (int it = 0; it < 100 && hi - lo > 1e-10; ++it) {
    double x = (lo * fhi - hi * flo) / (fhi - flo);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);  // (flat or lost to rounding: bisect)
    const double fx = f(x);
    if (fx == 0.0 || std::abs(x - last) < 1e-12) return x;
    last = x;
    if ((fx > 0.0) == (flo > 0.0)) {
      lo = x;
      flo = fx;
      if (side == -1) fhi *= 0.5;
      side = -1;
    } else {
      hi = x;
      fhi = fx;
      if (side == 1) flo *= 0.5;
      side = 1;
    }
  }
  return 0.5 * (lo + hi);
}

// First root of the ray-torus quartic. The ray is clipped to the torus' bounding sphere and axial
// slab; on [0, U] the quartic's monotone pieces are bounded by the roots of its derivative, found
// in turn between the roots of the second derivative (a quadratic), so every sign change is
// isolated and the first one is refined by bisection: robust at grazing angles and tangencies.
bool torusHit(const Compiled& c, const Vec3& o, const Vec3& d, double tmax, double& t, Vec3& n,
              bool& inside) {
  const Vec3 oc = o - c.center;
  const double outer = c.major + c.minor;
  const double b = oc.dot(d);
  const double disc = b * b - (oc.squaredNorm() - outer * outer);
  if (disc < 0.0) return false;
  const double sq = std::sqrt(disc);
  double lo = std::max(-b - sq, 0.0), hi = std::min(-b + sq, tmax);
  const double ao = oc.dot(c.axis), ad = d.dot(c.axis);
  if (std::abs(ad) < kTiny) {
    if (std::abs(ao) > c.minor) return false;
  } else {
    double a0 = (-c.minor - ao) / ad, a1 = (c.minor - ao) / ad;
    if (a0 > a1) std::swap(a0, a1);
    lo = std::max(lo, a0);
    hi = std::min(hi, a1);
  }
  if (lo > hi) return false;
  // Quartic in u = t - lo: F = (|q|^2 + R^2 - r^2)^2 - 4 R^2 rho^2, F > 0 outside.
  const Vec3 q0 = oc + lo * d;
  const double R2 = c.major * c.major;
  const double B = 2.0 * q0.dot(d), C = q0.squaredNorm();
  const double E = C + R2 - c.minor * c.minor;
  const double qa = q0.dot(c.axis);
  const double P = 1.0 - ad * ad, Q = 2.0 * (q0.dot(d) - qa * ad), S = C - qa * qa;
  const double c3 = 2.0 * B, c2 = B * B + 2.0 * E - 4.0 * R2 * P;
  const double c1 = 2.0 * B * E - 4.0 * R2 * Q, c0 = E * E - 4.0 * R2 * S;
  const auto F = [&](double u) { return (((u + c3) * u + c2) * u + c1) * u + c0; };
  const auto F1 = [&](double u) { return ((4.0 * u + 3.0 * c3) * u + 2.0 * c2) * u + c1; };
  const double U = hi - lo;
  double u_hit = -1.0;
  const double f0 = F(0.0);
  if (f0 <= 0.0) {
    u_hit = 0.0;
  } else {
    // Breakpoints of F' (roots of F'' = 12u^2 + 6 c3 u + 2 c2) inside (0, U).
    std::array<double, 4> brk{0.0, 0.0, 0.0, 0.0};
    int nb = 0;
    brk[static_cast<std::size_t>(nb++)] = 0.0;
    const double qd = 36.0 * c3 * c3 - 96.0 * c2;
    if (qd > 0.0) {
      const double s = std::sqrt(qd);
      const double r0 = (-6.0 * c3 - s) / 24.0, r1 = (-6.0 * c3 + s) / 24.0;
      if (r0 > 0.0 && r0 < U) brk[static_cast<std::size_t>(nb++)] = r0;
      if (r1 > 0.0 && r1 < U) brk[static_cast<std::size_t>(nb++)] = r1;
    }
    brk[static_cast<std::size_t>(nb++)] = U;
    // Critical points of F in (0, U), ascending.
    std::array<double, 5> knots{};
    int nk = 0;
    knots[static_cast<std::size_t>(nk++)] = 0.0;
    for (int k = 0; k + 1 < nb; ++k) {
      const double l = brk[static_cast<std::size_t>(k)], r = brk[static_cast<std::size_t>(k + 1)];
      const double fl = F1(l), fr = F1(r);
      if ((fl > 0.0) != (fr > 0.0)) knots[static_cast<std::size_t>(nk++)] = bisect(F1, l, r, fl);
    }
    knots[static_cast<std::size_t>(nk++)] = U;
    double fl = f0;
    for (int k = 0; k + 1 < nk; ++k) {
      const double l = knots[static_cast<std::size_t>(k)],
                   r = knots[static_cast<std::size_t>(k + 1)];
      const double fr = F(r);
      if (fr <= 0.0) {
        u_hit = fr == 0.0 ? r : bisect(F, l, r, fl);
        break;
      }
      fl = fr;
    }
  }
  if (u_hit < 0.0) return false;
  t = lo + u_hit;
  inside = t <= 0.0 && f0 <= 0.0;
  torusSdf(c, o + t * d, n);
  return true;
}

// Exact first hit of compiled primitive c on [0, tmax] (d unit).
bool compiledHit(const Compiled& c, const Vec3& o, const Vec3& d, double tmax, double& t, Vec3& n) {
  bool inside = false;
  bool hit = false;
  switch (c.kind) {
    case PrimitiveKind::kFloor: {
      Aabb b;
      b.min = c.center - c.half;
      b.max = c.center + c.half;
      hit = boxHit(o, d, b, tmax, t, n, inside);
      break;
    }
    case PrimitiveKind::kBox: {
      Aabb b;
      b.min = -c.half;
      b.max = c.half;
      hit = boxHit(toLocal(c, o - c.center), toLocal(c, d), b, tmax, t, n, inside);
      n = toWorld(c, n);
      break;
    }
    case PrimitiveKind::kCylinder:
      hit = cylinderHit(c, o, d, tmax, t, n, inside);
      break;
    case PrimitiveKind::kRing:
      hit = torusHit(c, o, d, tmax, t, n, inside);
      break;
    case PrimitiveKind::kGate: {
      const Vec3 ol = toLocal(c, o - c.center), dl = toLocal(c, d);
      double best = kInf;
      for (int k = 0; k < c.bars; ++k) {
        double tk;
        Vec3 nk;
        bool in_k = false;
        if (boxHit(ol, dl, c.bar[static_cast<std::size_t>(k)], std::min(tmax, best), tk, nk,
                   in_k) &&
            tk < best) {
          best = tk;
          n = toWorld(c, nk);
          inside = in_k;
          hit = true;
        }
      }
      t = best;
      break;
    }
  }
  if (hit && inside) compiledSdf(c, o, n);  // origin inside: the normal of the nearest surface
  return hit;
}

bool finite(const Vec3& v) { return v.allFinite(); }

[[noreturn]] void invalid(const Primitive& p, const std::string& what) {
  throw std::invalid_argument(std::string(kindName(p.kind())) + " '" + p.id + "': " + what);
}

void positive(const Primitive& p, double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) invalid(p, std::string(name) + " must be positive");
}

Compiled compile(Primitive& p) {
  Compiled c;
  c.kind = p.kind();
  if (!p.color.allFinite() || p.color.minCoeff() < 0.0f || p.color.maxCoeff() > 1.0f)
    invalid(p, "color components must lie in [0, 1]");
  switch (c.kind) {
    case PrimitiveKind::kFloor: {
      const Floor& f = std::get<Floor>(p.shape);
      if (!f.min.allFinite() || !f.max.allFinite() || !(f.max.x() > f.min.x()) ||
          !(f.max.y() > f.min.y()))
        invalid(p, "max must exceed min");
      positive(p, f.thickness, "thickness");
      c.center =
          Vec3(0.5 * (f.min.x() + f.max.x()), 0.5 * (f.min.y() + f.max.y()), -0.5 * f.thickness);
      c.half =
          Vec3(0.5 * (f.max.x() - f.min.x()), 0.5 * (f.max.y() - f.min.y()), 0.5 * f.thickness);
      c.box.min = c.center - c.half;
      c.box.max = c.center + c.half;
      break;
    }
    case PrimitiveKind::kCylinder: {
      const Cylinder& y = std::get<Cylinder>(p.shape);
      if (!y.center.allFinite()) invalid(p, "center must be finite");
      positive(p, y.radius, "radius");
      if (!std::isfinite(y.z_min) || !std::isfinite(y.z_max) || !(y.z_max > y.z_min))
        invalid(p, "z_max must exceed z_min");
      c.center = Vec3(y.center.x(), y.center.y(), 0.5 * (y.z_min + y.z_max));
      c.major = y.radius;
      c.z_lo = y.z_min;
      c.z_hi = y.z_max;
      c.box.min = Vec3(y.center.x() - y.radius, y.center.y() - y.radius, y.z_min);
      c.box.max = Vec3(y.center.x() + y.radius, y.center.y() + y.radius, y.z_max);
      break;
    }
    case PrimitiveKind::kBox: {
      const Box& b = std::get<Box>(p.shape);
      if (!finite(b.center) || !std::isfinite(b.yaw)) invalid(p, "center and yaw must be finite");
      for (int k = 0; k < 3; ++k) positive(p, b.size(k), "size");
      c.center = b.center;
      c.c = std::cos(b.yaw);
      c.s = std::sin(b.yaw);
      c.half = 0.5 * b.size;
      const Vec3 ext(std::abs(c.c) * c.half.x() + std::abs(c.s) * c.half.y(),
                     std::abs(c.s) * c.half.x() + std::abs(c.c) * c.half.y(), c.half.z());
      c.box.min = c.center - ext;
      c.box.max = c.center + ext;
      break;
    }
    case PrimitiveKind::kRing: {
      Ring& r = std::get<Ring>(p.shape);
      if (!finite(r.center) || !finite(r.normal)) invalid(p, "center and normal must be finite");
      if (!(r.normal.norm() > 1e-9)) invalid(p, "normal must not be zero");
      r.normal.normalize();
      positive(p, r.inner_radius, "inner_radius");
      positive(p, r.thickness, "thickness");
      c.center = r.center;
      c.axis = r.normal;
      c.minor = 0.5 * r.thickness;
      c.major = r.inner_radius + c.minor;
      // Extent of the torus along world axis k: R sqrt(1 - n_k^2) + r.
      for (int k = 0; k < 3; ++k) {
        const double e = c.major * std::sqrt(std::max(0.0, 1.0 - c.axis(k) * c.axis(k))) + c.minor;
        c.box.min(k) = c.center(k) - e;
        c.box.max(k) = c.center(k) + e;
      }
      break;
    }
    case PrimitiveKind::kGate: {
      const Gate& g = std::get<Gate>(p.shape);
      if (!finite(g.center) || !std::isfinite(g.yaw)) invalid(p, "center and yaw must be finite");
      positive(p, g.inner_width, "inner_width");
      positive(p, g.inner_height, "inner_height");
      positive(p, g.bar_thickness, "bar_thickness");
      positive(p, g.bar_depth, "bar_depth");
      c.center = g.center;
      c.c = std::cos(g.yaw);
      c.s = std::sin(g.yaw);
      c.wi = 0.5 * g.inner_width;
      c.hi = 0.5 * g.inner_height;
      c.wo = c.wi + g.bar_thickness;
      c.ho = c.hi + g.bar_thickness;
      c.hd = 0.5 * g.bar_depth;
      auto bar = [&c](int k, double y0, double y1, double z0, double z1) {
        c.bar[static_cast<std::size_t>(k)].min = Vec3(-c.hd, y0, z0);
        c.bar[static_cast<std::size_t>(k)].max = Vec3(c.hd, y1, z1);
      };
      bar(0, -c.wo, c.wo, c.hi, c.ho);    // top
      bar(1, -c.wo, c.wo, -c.ho, -c.hi);  // bottom
      bar(2, c.wi, c.wo, -c.hi, c.hi);    // left
      bar(3, -c.wo, -c.wi, -c.hi, c.hi);  // right
      c.bars = 4;
      const double floor_local = -g.center.z();
      if (g.posts && floor_local < -c.ho - 1e-9) {
        bar(4, c.wi, c.wo, floor_local, -c.ho);
        bar(5, -c.wo, -c.wi, floor_local, -c.ho);
        c.bars = 6;
      }
      const double zlo = c.bars == 6 ? 0.0 : g.center.z() - c.ho;
      const Vec3 ext(std::abs(c.c) * c.hd + std::abs(c.s) * c.wo,
                     std::abs(c.s) * c.hd + std::abs(c.c) * c.wo, 0.0);
      c.box.min = Vec3(g.center.x() - ext.x(), g.center.y() - ext.y(), zlo);
      c.box.max = Vec3(g.center.x() + ext.x(), g.center.y() + ext.y(), g.center.z() + c.ho);
      break;
    }
  }
  c.sphere_center = 0.5 * (c.box.min + c.box.max);
  c.sphere_radius = 0.5 * (c.box.max - c.box.min).norm();
  return c;
}

}  // namespace

Eigen::Vector3d axisFromYawPitch(double yaw, double pitch) {
  return Vec3(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch));
}

const char* kindName(PrimitiveKind kind) {
  switch (kind) {
    case PrimitiveKind::kFloor:
      return "floor";
    case PrimitiveKind::kCylinder:
      return "cylinder";
    case PrimitiveKind::kBox:
      return "box";
    case PrimitiveKind::kRing:
      return "ring";
    case PrimitiveKind::kGate:
      return "gate";
  }
  return "?";
}

World::World(const Aabb& bounds, const WorldConfig& config) : bounds_(bounds), config_(config) {
  if (!bounds.min.allFinite() || !bounds.max.allFinite() ||
      (bounds.max - bounds.min).minCoeff() < 0.0)
    throw std::invalid_argument("world bounds: max must not be below min");
  if (!(config.grid_cell > 0.0)) throw std::invalid_argument("world grid_cell must be positive");
  const Vec3 ext = bounds.max - bounds.min;
  nx_ = std::max(1, static_cast<int>(std::ceil(ext.x() / config.grid_cell)));
  ny_ = std::max(1, static_cast<int>(std::ceil(ext.y() / config.grid_cell)));
  if (static_cast<double>(nx_) * ny_ > 4e6) throw std::invalid_argument("world grid too large");
  cells_.resize(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_));
  z_lo_ = kInf;
  z_hi_ = -kInf;
}

int World::add(Primitive primitive) {
  if (primitive.id.empty()) invalid(primitive, "id must not be empty");
  if (find(primitive.id) >= 0) invalid(primitive, "duplicate id");
  Compiled c = compile(primitive);
  primitives_.push_back(std::move(primitive));
  compiled_.push_back(c);
  boxes_.push_back(c.box);
  const int index = size() - 1;
  insertIntoGrid(index);
  return index;
}

int World::addFloor(const Eigen::Vector3f& color) {
  Primitive p;
  p.id = "floor";
  p.shape = Floor{bounds_.min.head<2>(), bounds_.max.head<2>(), 0.5};
  p.color = color;
  return add(std::move(p));
}

void World::insertIntoGrid(int index) {
  const Compiled& c = compiled_[static_cast<std::size_t>(index)];
  const double cell = config_.grid_cell;
  const double fx0 = (c.box.min.x() - bounds_.min.x()) / cell;
  const double fx1 = (c.box.max.x() - bounds_.min.x()) / cell;
  const double fy0 = (c.box.min.y() - bounds_.min.y()) / cell;
  const double fy1 = (c.box.max.y() - bounds_.min.y()) / cell;
  const bool inside = fx0 >= 0.0 && fy0 >= 0.0 && fx1 <= nx_ && fy1 <= ny_;
  const int x0 = static_cast<int>(std::floor(fx0)), x1 = std::min(nx_ - 1, static_cast<int>(fx1));
  const int y0 = static_cast<int>(std::floor(fy0)), y1 = std::min(ny_ - 1, static_cast<int>(fy1));
  const double cells = (static_cast<double>(x1) - x0 + 1.0) * (static_cast<double>(y1) - y0 + 1.0);
  if (!inside || c.kind == PrimitiveKind::kFloor || cells > config_.max_cells_per_primitive) {
    global_.push_back(index);
    return;
  }
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_) +
             static_cast<std::size_t>(x)]
          .push_back(index);
  z_lo_ = std::min(z_lo_, c.box.min.z());
  z_hi_ = std::max(z_hi_, c.box.max.z());
}

int World::find(std::string_view id) const {
  for (int i = 0; i < size(); ++i)
    if (primitives_[static_cast<std::size_t>(i)].id == id) return i;
  return -1;
}

Aabb World::primitiveBounds(int i) const { return compiled_.at(static_cast<std::size_t>(i)).box; }

WorldDistance World::primitiveDistance(int i, const Eigen::Vector3d& p) const {
  WorldDistance out;
  out.distance = compiledSdf(compiled_.at(static_cast<std::size_t>(i)), p, out.gradient);
  out.primitive = i;
  return out;
}

WorldDistance World::signedDistance(const Eigen::Vector3d& p) const {
  WorldDistance best;
  Vec3 g;
  const auto test = [&](int i) {
    const Compiled& c = compiled_[static_cast<std::size_t>(i)];
    // Bounding-sphere lower bound: skip primitives that cannot be nearer than the best so far.
    if ((p - c.sphere_center).norm() - c.sphere_radius >= best.distance) return;
    const double d = compiledSdf(c, p, g);
    if (d < best.distance) {
      best.distance = d;
      best.gradient = g;
      best.primitive = i;
    }
  };
  for (int i : global_) test(i);
  if (z_hi_ < z_lo_) return best;
  // Rings of cells about p's cell, nearest first: a primitive first met in ring k lies at least
  // (k - 1) cells away in x or y, which bounds its distance from below.
  const double cell = config_.grid_cell;
  const int cx =
      std::clamp(static_cast<int>(std::floor((p.x() - bounds_.min.x()) / cell)), 0, nx_ - 1);
  const int cy =
      std::clamp(static_cast<int>(std::floor((p.y() - bounds_.min.y()) / cell)), 0, ny_ - 1);
  const int kmax = std::max({cx, nx_ - 1 - cx, cy, ny_ - 1 - cy});
  const auto visit = [&](int x, int y) {
    if (x < 0 || y < 0 || x >= nx_ || y >= ny_) return;
    for (int i : cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_) +
                        static_cast<std::size_t>(x)])
      test(i);
  };
  for (int k = 0; k <= kmax; ++k) {
    if ((k - 1) * cell >= best.distance) break;
    if (k == 0) {
      visit(cx, cy);
      continue;
    }
    for (int x = cx - k; x <= cx + k; ++x) {
      visit(x, cy - k);
      visit(x, cy + k);
    }
    for (int y = cy - k + 1; y <= cy + k - 1; ++y) {
      visit(cx - k, y);
      visit(cx + k, y);
    }
  }
  return best;
}

traj::DistanceSample World::evaluate(const Eigen::Vector3d& p, double /*t*/) const {
  const WorldDistance d = signedDistance(p);
  traj::DistanceSample s;
  s.distance = d.distance;
  s.gradient = d.gradient;
  return s;
}

RayHit World::primitiveRaycast(int i, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                               double max_range) const {
  RayHit out;
  const double len = dir.norm();
  if (!(len > 0.0) || !origin.allFinite() || !(max_range >= 0.0)) return out;
  const Vec3 d = dir / len;
  double t;
  Vec3 n;
  if (compiledHit(compiled_.at(static_cast<std::size_t>(i)), origin, d, max_range, t, n)) {
    out = {true, t, origin + t * d, n, i};
  }
  return out;
}

RayHit World::raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                      double max_range) const {
  RayHit out;
  const double len = dir.norm();
  if (!(len > 0.0) || !origin.allFinite() || !(max_range >= 0.0)) return out;
  const Vec3 d = dir / len;
  const Vec3 inv = d.cwiseInverse();
  double best = max_range;
  int best_i = -1;
  Vec3 best_n = Vec3::Zero();
  const auto test = [&](int i) {
    if (!boxOverlap(origin, inv, boxes_[static_cast<std::size_t>(i)], best)) return;  // reject
    const Compiled& c = compiled_[static_cast<std::size_t>(i)];
    double t;
    Vec3 n;
    if (compiledHit(c, origin, d, best, t, n) && (t < best || best_i < 0)) {
      best = t;
      best_i = i;
      best_n = n;
    }
  };
  for (int i : global_) test(i);
  if (z_hi_ >= z_lo_) {
    // Clip the ray to the grid's box, then walk its xy cells in order (Amanatides-Woo).
    Aabb grid;
    grid.min = Vec3(bounds_.min.x(), bounds_.min.y(), z_lo_);
    grid.max = Vec3(bounds_.min.x() + nx_ * config_.grid_cell,
                    bounds_.min.y() + ny_ * config_.grid_cell, z_hi_);
    double t0, t1;
    int axis;
    if (slab(origin, d, grid, t0, t1, axis) && t1 >= 0.0 && t0 <= best) {
      t0 = std::max(t0, 0.0);
      t1 = std::min(t1, best);
      const double cell = config_.grid_cell;
      const Vec3 p0 = origin + t0 * d;
      int ix = std::clamp(static_cast<int>(std::floor((p0.x() - grid.min.x()) / cell)), 0, nx_ - 1);
      int iy = std::clamp(static_cast<int>(std::floor((p0.y() - grid.min.y()) / cell)), 0, ny_ - 1);
      const int sx = d.x() > 0.0 ? 1 : -1, sy = d.y() > 0.0 ? 1 : -1;
      const bool mx = std::abs(d.x()) >= kTiny, my = std::abs(d.y()) >= kTiny;
      double tx = mx ? (grid.min.x() + (ix + (sx > 0)) * cell - origin.x()) / d.x() : kInf;
      double ty = my ? (grid.min.y() + (iy + (sy > 0)) * cell - origin.y()) / d.y() : kInf;
      const double dtx = mx ? cell / std::abs(d.x()) : kInf;
      const double dty = my ? cell / std::abs(d.y()) : kInf;
      for (;;) {
        for (int i : cells_[static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) +
                            static_cast<std::size_t>(ix)])
          test(i);
        const double exit = std::min({tx, ty, t1});
        if (best <= exit || exit >= std::min(t1, best)) break;
        if (tx < ty) {
          ix += sx;
          tx += dtx;
          if (ix < 0 || ix >= nx_) break;
        } else {
          iy += sy;
          ty += dty;
          if (iy < 0 || iy >= ny_) break;
        }
      }
    }
  }
  if (best_i >= 0) out = {true, best, origin + best * d, best_n, best_i};
  return out;
}

void ViewRays::build(const World& world, const Eigen::Vector3d& origin,
                     const Eigen::Matrix3d& world_from_camera, const geometry::PinholeIntrinsics& k,
                     double max_range) {
  world_ = &world;
  origin_ = origin;
  camera_from_world_ = world_from_camera.transpose();
  k_ = k;
  max_range_ = max_range;
  tx_ = std::max(0, (k.width + kTile - 1) / kTile);
  ty_ = std::max(0, (k.height + kTile - 1) / kTile);
  const std::size_t tiles = static_cast<std::size_t>(tx_) * static_cast<std::size_t>(ty_);
  start_.assign(tiles + 1, 0);
  entries_.clear();
  spans_.clear();
  probe_.assign(world.compiled_.size(), Probe{});
  if (!origin.allFinite() || !(max_range >= 0.0) || !camera_from_world_.allFinite()) {
    max_range_ = -1.0;
    return;
  }
  // Per primitive its near bound (the distance from the origin to its box) and the tile
  // rectangle its box's projection covers: the projection of a box wholly in front of the camera
  // lies within its corners' projections; a box reaching the camera plane covers every tile.
  constexpr double kPad = 1.0;  // px: rounding between corners and rays never crosses a tile
  for (std::size_t i = 0; i < world.compiled_.size(); ++i) {
    const Compiled& c = world.compiled_[i];
    const Aabb& b = c.box;
    const double near = (b.min - origin).cwiseMax(origin - b.max).cwiseMax(0.0).norm();
    if (near > max_range) continue;
    double zmin = kInf, zmax = -kInf;
    std::array<Vec3, 8> cam;
    for (std::size_t j = 0; j < 8; ++j) {
      const Vec3 p((j & 1) ? b.max.x() : b.min.x(), (j & 2) ? b.max.y() : b.min.y(),
                   (j & 4) ? b.max.z() : b.min.z());
      cam[j] = camera_from_world_ * (p - origin);
      zmin = std::min(zmin, cam[j].z());
      zmax = std::max(zmax, cam[j].z());
    }
    if (zmax < 0.0) continue;  // wholly behind: no ray into the image meets it
    float near_f = static_cast<float>(near);
    if (near_f > near) near_f = std::nextafter(near_f, 0.0f);
    Span s{{near_f, static_cast<std::int32_t>(i)}, 0, tx_ - 1, 0, ty_ - 1};
    if (zmin > 1e-9) {
      double umin = kInf, umax = -kInf, vmin = kInf, vmax = -kInf;
      for (const Vec3& q : cam) {
        const double u = k.fx * q.x() / q.z() + k.cx, v = k.fy * q.y() / q.z() + k.cy;
        umin = std::min(umin, u);
        umax = std::max(umax, u);
        vmin = std::min(vmin, v);
        vmax = std::max(vmax, v);
      }
      // pixel u covers [u - 0.5, u + 0.5): tile floor((u + 0.5) / kTile)
      const auto tile = [](double x) { return std::floor((x + 0.5) / kTile); };
      const double x0 = tile(umin - kPad), x1 = tile(umax + kPad);
      const double y0 = tile(vmin - kPad), y1 = tile(vmax + kPad);
      if (x1 < 0.0 || y1 < 0.0 || x0 >= tx_ || y0 >= ty_) continue;  // outside the image
      s.x0 = static_cast<int>(std::max(x0, 0.0));
      s.x1 = static_cast<int>(std::min(x1, tx_ - 1.0));
      s.y0 = static_cast<int>(std::max(y0, 0.0));
      s.y1 = static_cast<int>(std::min(y1, ty_ - 1.0));
    }
    Probe& probe = probe_[i];
    if (c.kind == PrimitiveKind::kFloor && origin.z() > b.max.z() && origin.x() > b.min.x() &&
        origin.x() < b.max.x() && origin.y() > b.min.y() && origin.y() < b.max.y()) {
      probe.mode = Mode::kFloorAbove;
    } else if (c.kind == PrimitiveKind::kCylinder && origin.z() > c.z_lo && origin.z() < c.z_hi) {
      const double ox = origin.x() - c.center.x(), oy = origin.y() - c.center.y();
      const double cc = ox * ox + oy * oy - c.major * c.major;
      if (cc > 0.0) probe = {ox, oy, cc, 1.0 / c.major, Mode::kCylinderSide};
    }
    spans_.push_back(s);
  }
  // Nearest first overall, so that every tile's list comes out sorted by the counting fill.
  std::sort(spans_.begin(), spans_.end(), [](const Span& a, const Span& b) {
    return a.entry.near < b.entry.near ||
           (a.entry.near == b.entry.near && a.entry.index < b.entry.index);
  });
  const auto each = [&](const Span& s, auto&& f) {
    for (int y = s.y0; y <= s.y1; ++y)
      for (int x = s.x0; x <= s.x1; ++x)
        f(static_cast<std::size_t>(y) * static_cast<std::size_t>(tx_) +
          static_cast<std::size_t>(x));
  };
  for (const Span& s : spans_) each(s, [&](std::size_t t) { ++start_[t + 1]; });
  for (std::size_t t = 0; t < tiles; ++t) start_[t + 1] += start_[t];
  entries_.resize(static_cast<std::size_t>(start_[tiles]));
  fill_.assign(start_.begin(), start_.end() - 1);
  for (const Span& s : spans_) {
    each(s, [&](std::size_t t) { entries_[static_cast<std::size_t>(fill_[t]++)] = s.entry; });
  }
}

RayHit ViewRays::raycast(const Eigen::Vector3d& dir, double max_range) const {
  if (world_ == nullptr) return {};
  const Vec3 cam = camera_from_world_ * dir;
  if (!(cam.z() > 0.0) || !(max_range <= max_range_))
    return world_->raycast(origin_, dir, max_range);
  const double iz = 1.0 / cam.z();
  const double u = k_.fx * cam.x() * iz + k_.cx + 0.5, v = k_.fy * cam.y() * iz + k_.cy + 0.5;
  if (!(u >= 0.0 && v >= 0.0 && u < k_.width && v < k_.height))
    return world_->raycast(origin_, dir, max_range);
  RayHit out;
  const double len = dir.norm();
  if (!(len > 0.0)) return out;
  const Vec3 d = dir * (1.0 / len);
  Vec3 inv;
  bool have_inv = false;
  const std::size_t tile =
      static_cast<std::size_t>(static_cast<int>(v) / kTile) * static_cast<std::size_t>(tx_) +
      static_cast<std::size_t>(static_cast<int>(u) / kTile);
  const double a2 = d.x() * d.x() + d.y() * d.y();  // the cylinders' quadratic term
  double best = max_range;
  int best_i = -1;
  Vec3 best_n = Vec3::Zero();
  for (int e = start_[tile], end = start_[tile + 1]; e < end; ++e) {
    const Entry& entry = entries_[static_cast<std::size_t>(e)];
    if (entry.near > best) break;  // this one and the rest lie beyond
    const auto i = static_cast<std::size_t>(entry.index);
    const Probe& q = probe_[i];
    double t = 0.0;
    Vec3 n;
    switch (q.mode) {
      case Mode::kFloorAbove: {
        // From above the top within the xy bounds, the slab is entered through the top or not
        // at all (as boxHit's slab test computes it).
        if (d.z() > -kTiny) continue;
        const Aabb& b = world_->boxes_[i];
        t = (b.max.z() - origin_.z()) * (1.0 / d.z());
        if (t > best) continue;
        const double x = origin_.x() + t * d.x(), y = origin_.y() + t * d.y();
        if (x < b.min.x() || x > b.max.x() || y < b.min.y() || y > b.max.y()) continue;
        n = Vec3::UnitZ();
        break;
      }
      case Mode::kCylinderSide: {
        // Outside the circle, between the caps: the first hit is the side's near root or none
        // (cylinderHit's stable root; the caps bound the ray's stay from behind only).
        const double bh = q.ox * d.x() + q.oy * d.y();
        if (bh >= 0.0) continue;  // moving away in xy
        const double disc = bh * bh - a2 * q.cc;
        if (disc < 0.0) continue;
        t = q.cc / (std::sqrt(disc) - bh);
        if (t > best) continue;
        const Compiled& c = world_->compiled_[i];
        const double z = origin_.z() + t * d.z();
        if (z < c.z_lo || z > c.z_hi) continue;
        n = Vec3((q.ox + t * d.x()) * q.inv_r, (q.oy + t * d.y()) * q.inv_r, 0.0);
        break;
      }
      case Mode::kGeneric: {
        if (!have_inv) {
          inv = d.cwiseInverse();
          have_inv = true;
        }
        if (!boxOverlap(origin_, inv, world_->boxes_[i], best)) continue;
        if (!compiledHit(world_->compiled_[i], origin_, d, best, t, n)) continue;
        break;
      }
    }
    if (t < best || best_i < 0) {
      best = t;
      best_i = static_cast<int>(i);
      best_n = n;
    }
  }
  if (best_i >= 0) out = {true, best, origin_ + best * d, best_n, best_i};
  return out;
}

Eigen::Vector3d World::forwardNormal(int i) const {
  const Compiled& c = compiled_.at(static_cast<std::size_t>(i));
  if (c.kind == PrimitiveKind::kRing) return c.axis;
  if (c.kind == PrimitiveKind::kGate) return Vec3(c.c, c.s, 0.0);
  throw std::invalid_argument(std::string(kindName(c.kind)) + " '" + primitive(i).id +
                              "' is not a ring or a gate");
}

Pass World::passes(int i, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double margin) const {
  const Vec3 n = forwardNormal(i);  // throws for anything else
  const Compiled& c = compiled_[static_cast<std::size_t>(i)];
  Pass out;
  const double sa = n.dot(a - c.center), sb = n.dot(b - c.center);
  if (sa < 0.0 && sb >= 0.0) {
    out.direction = 1;
  } else if (sa >= 0.0 && sb < 0.0) {
    out.direction = -1;
  } else {
    return out;
  }
  out.point = a + (sa / (sa - sb)) * (b - a);
  const Vec3 r = out.point - c.center;
  if (c.kind == PrimitiveKind::kRing) {
    out.clearance = c.major - c.minor - (r - r.dot(n) * n).norm();
  } else {
    const Vec3 q = toLocal(c, r);
    Vec2 g;
    out.clearance = -boxSdf<2>(Vec2(q.y(), q.z()), Vec2(c.wi, c.hi), g);
  }
  out.through = out.clearance >= margin;
  return out;
}

}  // namespace gpa::sim
