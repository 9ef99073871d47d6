// The simulator's world against independent truth: each primitive's signed distance against brute
// force over a dense sampling of its surface (written here from the shapes' definitions, with an
// independent inside test), gradients against central differences, ray hits against the distance
// field (the hit lies on the surface, no earlier point of the ray lies inside) and against
// analytic hits, grazing rays at the torus, the grid walk against testing every primitive, and the
// pass test on hand-made segments.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <functional>
#include <iostream>
#include <numbers>
#include <random>

#include "hardware/sim/world.hpp"

using namespace gpa::sim;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Sample {
  Vector3d p, n;
};

// Rotation about z and the test's own local frames.
Vector3d rotz(double yaw, const Vector3d& v) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y(), v.z()};
}

// The faces of the local box [lo, hi] at spacing h, mapped to the world by rotation yaw + offset.
void boxFaces(const Vector3d& lo, const Vector3d& hi, double h, double yaw, const Vector3d& off,
              std::vector<Sample>& out) {
  for (int k = 0; k < 3; ++k) {
    const int a = (k + 1) % 3, b = (k + 2) % 3;
    const int na = std::max(1, static_cast<int>(std::ceil((hi(a) - lo(a)) / h)));
    const int nb = std::max(1, static_cast<int>(std::ceil((hi(b) - lo(b)) / h)));
    for (int side = 0; side < 2; ++side) {
      Vector3d n = Vector3d::Zero();
      n(k) = side ? 1.0 : -1.0;
      for (int i = 0; i <= na; ++i)
        for (int j = 0; j <= nb; ++j) {
          Vector3d q;
          q(k) = side ? hi(k) : lo(k);
          q(a) = lo(a) + (hi(a) - lo(a)) * i / na;
          q(b) = lo(b) + (hi(b) - lo(b)) * j / nb;
          out.push_back({rotz(yaw, q) + off, rotz(yaw, n)});
        }
    }
  }
}

bool inBox(const Vector3d& q, const Vector3d& lo, const Vector3d& hi) {
  return (q.array() > lo.array()).all() && (q.array() < hi.array()).all();
}

// The gate's bars (and posts) in its local frame, from the Gate's fields.
std::vector<std::pair<Vector3d, Vector3d>> gateBars(const Gate& g) {
  const double wi = g.inner_width / 2, hi = g.inner_height / 2, t = g.bar_thickness,
               d = g.bar_depth / 2;
  std::vector<std::pair<Vector3d, Vector3d>> bars = {{{-d, -wi - t, hi}, {d, wi + t, hi + t}},
                                                     {{-d, -wi - t, -hi - t}, {d, wi + t, -hi}},
                                                     {{-d, wi, -hi}, {d, wi + t, hi}},
                                                     {{-d, -wi - t, -hi}, {d, -wi, hi}}};
  if (g.posts && g.center.z() > hi + t) {
    bars.push_back({{-d, wi, -g.center.z()}, {d, wi + t, -hi - t}});
    bars.push_back({{-d, -wi - t, -g.center.z()}, {d, -wi, -hi - t}});
  }
  return bars;
}

// An independent model of each shape: inside test and surface samples (spacing about h).
struct Model {
  std::function<bool(const Vector3d&)> inside;
  std::vector<Sample> surface;
  bool exact_inside = true;  // false: the distance inside is only a bound (gate posts)
};

Model model(const Primitive& prim, double h) {
  Model m;
  if (const auto* c = std::get_if<Cylinder>(&prim.shape)) {
    m.inside = [c](const Vector3d& p) {
      return (p.head<2>() - c->center).norm() < c->radius && p.z() > c->z_min && p.z() < c->z_max;
    };
    const int na = static_cast<int>(std::ceil(2 * std::numbers::pi * c->radius / h));
    const int nz = static_cast<int>(std::ceil((c->z_max - c->z_min) / h));
    const int nr = static_cast<int>(std::ceil(c->radius / h));
    for (int a = 0; a < na; ++a) {
      const double th = 2 * std::numbers::pi * a / na;
      const Vector3d e(std::cos(th), std::sin(th), 0);
      for (int k = 0; k <= nz; ++k)
        m.surface.push_back(
            {Vector3d(c->center.x(), c->center.y(), c->z_min + (c->z_max - c->z_min) * k / nz) +
                 c->radius * e,
             e});
      for (int k = 0; k <= nr; ++k)
        for (int side = 0; side < 2; ++side)
          m.surface.push_back({Vector3d(c->center.x(), c->center.y(), side ? c->z_max : c->z_min) +
                                   c->radius * k / nr * e,
                               Vector3d(0, 0, side ? 1 : -1)});
    }
  } else if (const auto* b = std::get_if<Box>(&prim.shape)) {
    m.inside = [b](const Vector3d& p) {
      return inBox(rotz(-b->yaw, p - b->center), -b->size / 2, b->size / 2);
    };
    boxFaces(-b->size / 2, b->size / 2, h, b->yaw, b->center, m.surface);
  } else if (const auto* f = std::get_if<Floor>(&prim.shape)) {
    const Vector3d lo(f->min.x(), f->min.y(), -f->thickness), hi(f->max.x(), f->max.y(), 0.0);
    m.inside = [lo, hi](const Vector3d& p) { return inBox(p, lo, hi); };
    boxFaces(lo, hi, h, 0.0, Vector3d::Zero(), m.surface);
  } else if (const auto* r = std::get_if<Ring>(&prim.shape)) {
    const Vector3d n = r->normal.normalized();
    const double rr = r->thickness / 2, R = r->inner_radius + rr;
    m.inside = [r, n, R, rr](const Vector3d& p) {
      const Vector3d q = p - r->center;
      const double a = q.dot(n), rho = (q - a * n).norm();
      return (rho - R) * (rho - R) + a * a < rr * rr;
    };
    const Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
    const int nu = static_cast<int>(std::ceil(2 * std::numbers::pi * (R + rr) / h));
    const int nv = static_cast<int>(std::ceil(2 * std::numbers::pi * rr / h));
    for (int i = 0; i < nu; ++i)
      for (int j = 0; j < nv; ++j) {
        const double u = 2 * std::numbers::pi * i / nu, v = 2 * std::numbers::pi * j / nv;
        const Vector3d radial = std::cos(u) * e1 + std::sin(u) * e2;
        const Vector3d normal = std::cos(v) * radial + std::sin(v) * n;
        m.surface.push_back({r->center + R * radial + rr * normal, normal});
      }
  } else if (const auto* g = std::get_if<Gate>(&prim.shape)) {
    const auto bars = gateBars(*g);
    m.inside = [g, bars](const Vector3d& p) {
      const Vector3d q = rotz(-g->yaw, p - g->center);
      for (const auto& [lo, hi] : bars)
        if (inBox(q, lo, hi)) return true;
      return false;
    };
    std::vector<Sample> faces;
    for (const auto& [lo, hi] : bars) boxFaces(lo, hi, h, g->yaw, g->center, faces);
    // Keep the samples on the union's boundary (a step along the face normal leaves it).
    for (const Sample& s : faces)
      if (!m.inside(s.p + 1e-7 * s.n)) m.surface.push_back(s);
    m.exact_inside = bars.size() == 4;
  }
  return m;
}

double bruteForce(const Model& m, const Vector3d& p) {
  double best = 1e18;
  for (const Sample& s : m.surface) best = std::min(best, (p - s.p).squaredNorm());
  return m.inside(p) ? -std::sqrt(best) : std::sqrt(best);
}

Primitive make(const std::string& id, Shape shape) {
  Primitive p;
  p.id = id;
  p.shape = shape;
  return p;
}

// One of each kind, in awkward poses.
std::vector<Primitive> testPrimitives() {
  Gate g1;
  g1.center = Vector3d(0.2, 0.1, 1.5);
  g1.yaw = 60 * kDeg;
  g1.inner_width = 1.2;
  g1.inner_height = 0.8;
  g1.bar_thickness = 0.1;
  g1.bar_depth = 0.15;
  Gate g2 = g1;
  g2.center = Vector3d(-0.3, 0.4, 1.4);
  g2.yaw = -20 * kDeg;
  g2.inner_width = 2.0;
  g2.inner_height = 1.6;
  g2.bar_depth = 0.1;
  g2.posts = true;
  return {
      make("floor", Floor{Vector2d(-0.6, -0.5), Vector2d(0.6, 0.5), 0.2}),
      make("cylinder", Cylinder{Vector2d(0.5, -0.3), 0.4, 0.2, 2.0}),
      make("box", Box{Vector3d(1, 2, 1), Vector3d(1.0, 0.6, 1.4), 30 * kDeg}),
      make("ring_tilted",
           Ring{Vector3d(0, 0, 1.5), axisFromYawPitch(40 * kDeg, 25 * kDeg), 0.5, 0.1}),
      make("ring_fat", Ring{Vector3d(0.3, -0.2, 1.0), Vector3d(0, 0, 2), 0.3, 0.3}),
      make("gate", g1),
      make("gate_posts", g2),
  };
}

World single(const Primitive& p) {
  World w(Aabb{Vector3d(-6, -6, -1), Vector3d(6, 6, 6)});
  w.add(p);
  return w;
}

Vector3d uniformIn(std::mt19937& rng, const Aabb& b, double pad) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Vector3d p;
  for (int k = 0; k < 3; ++k) p(k) = b.min(k) - pad + (b.max(k) - b.min(k) + 2 * pad) * u(rng);
  return p;
}

// Independent "is any point of the ray on [0, t_end) inside?": steps of max(distance, 1e-4).
double minDistanceAlong(const World& w, const Vector3d& o, const Vector3d& d, double t_end) {
  double t = 0.0, lowest = 1e18;
  while (t < t_end) {
    const double s = w.signedDistance(o + t * d).distance;
    lowest = std::min(lowest, s);
    if (s < 0.0) break;
    t += std::max(s, 1e-4);
  }
  return lowest;
}

class PerPrimitive : public ::testing::TestWithParam<int> {};

}  // namespace

TEST_P(PerPrimitive, SignedDistanceMatchesBruteForce) {
  const Primitive prim = testPrimitives()[static_cast<std::size_t>(GetParam())];
  const World w = single(prim);
  const Model m = model(prim, 0.01);
  ASSERT_GT(m.surface.size(), 1000u);
  std::mt19937 rng(11 + GetParam());
  double worst = 0.0;
  int inside = 0;
  for (int i = 0; i < 200; ++i) {
    const Vector3d p = uniformIn(rng, w.primitiveBounds(0), 0.5);
    const double exact = w.primitiveDistance(0, p).distance;
    const bool in = m.inside(p);
    if (in && !m.exact_inside) continue;
    inside += in;
    const double brute = bruteForce(m, p);
    EXPECT_EQ(exact < 0.0, in) << prim.id << " at " << p.transpose();
    // Samples lie on the surface: brute force never undercuts the exact distance.
    EXPECT_LE(std::abs(exact), std::abs(brute) + 1e-9) << prim.id << " at " << p.transpose();
    EXPECT_NEAR(exact, brute, 8e-3) << prim.id << " at " << p.transpose();
    worst = std::max(worst, std::abs(exact - brute));
  }
  EXPECT_EQ(w.signedDistance(Vector3d(9, 9, 9)).primitive, 0);
  std::cout << prim.id << ": " << m.surface.size() << " surface samples, " << inside
            << " of 200 points inside, worst |exact - brute| = " << worst << " m\n";
}

TEST_P(PerPrimitive, GradientMatchesFiniteDifferences) {
  const Primitive prim = testPrimitives()[static_cast<std::size_t>(GetParam())];
  const World w = single(prim);
  std::mt19937 rng(23 + GetParam());
  const double h = 1e-6;
  int checked = 0, kinks = 0;
  double worst = 0.0;
  for (int i = 0; i < 400; ++i) {
    const Vector3d p = uniformIn(rng, w.primitiveBounds(0), 0.5);
    const WorldDistance d = w.signedDistance(p);
    EXPECT_NEAR(d.gradient.norm(), 1.0, 1e-9);
    Vector3d fd, fwd, bwd;
    for (int k = 0; k < 3; ++k) {
      Vector3d e = Vector3d::Zero();
      e(k) = h;
      const double fp = w.signedDistance(p + e).distance, fm = w.signedDistance(p - e).distance;
      fd(k) = (fp - fm) / (2 * h);
      fwd(k) = (fp - d.distance) / h;
      bwd(k) = (d.distance - fm) / h;
    }
    if ((fwd - bwd).cwiseAbs().maxCoeff() > 1e-3) {  // on a ridge of the field: no derivative
      ++kinks;
      continue;
    }
    ++checked;
    worst = std::max(worst, (fd - d.gradient).cwiseAbs().maxCoeff());
    EXPECT_LT((fd - d.gradient).cwiseAbs().maxCoeff(), 1e-5) << prim.id << " at " << p.transpose();
  }
  EXPECT_LT(kinks, 20) << prim.id;
  std::cout << prim.id << ": " << checked << " gradients checked, worst " << worst << ", " << kinks
            << " points on ridges skipped\n";
}

TEST_P(PerPrimitive, RaycastAgreesWithDistanceField) {
  const Primitive prim = testPrimitives()[static_cast<std::size_t>(GetParam())];
  const World w = single(prim);
  std::mt19937 rng(37 + GetParam());
  std::normal_distribution<double> gauss;
  const Model m = model(prim, 0.05);
  std::uniform_int_distribution<std::size_t> pick(0, m.surface.size() - 1);
  int hits = 0, misses = 0, inside = 0, normals_agree = 0;
  double worst_surface = 0.0;
  for (int i = 0; i < 1500; ++i) {
    const Vector3d o = uniformIn(rng, w.primitiveBounds(0), 1.5);
    Vector3d d = i % 4 == 3   ? Vector3d(gauss(rng), gauss(rng), gauss(rng))
                 : i % 4 == 2 ? Vector3d(uniformIn(rng, w.primitiveBounds(0), 0.0) - o)
                              : Vector3d(m.surface[pick(rng)].p - o);
    d.normalize();
    const RayHit hit = w.raycast(o, d, 10.0);
    const double d0 = w.signedDistance(o).distance;
    if (d0 < 0.0) {
      ++inside;
      ASSERT_TRUE(hit.hit);
      EXPECT_EQ(hit.range, 0.0);
      continue;
    }
    if (!hit.hit) {
      ++misses;
      EXPECT_GT(minDistanceAlong(w, o, d, 10.0), -1e-9)
          << prim.id << " missed " << o.transpose() << " -> " << d.transpose();
      continue;
    }
    ++hits;
    EXPECT_EQ(hit.primitive, 0);
    EXPECT_NEAR((hit.point - (o + hit.range * d)).norm(), 0.0, 1e-12);
    const WorldDistance s = w.signedDistance(hit.point);
    worst_surface = std::max(worst_surface, std::abs(s.distance));
    EXPECT_LT(std::abs(s.distance), 1e-6)
        << prim.id << " " << o.transpose() << " -> " << d.transpose();
    EXPECT_GT(minDistanceAlong(w, o, d, hit.range - 1e-6), -1e-9) << prim.id;
    EXPECT_NEAR(hit.normal.norm(), 1.0, 1e-9);
    EXPECT_LE(hit.normal.dot(d), 1e-9);
    // Just off a face the field's gradient is that face's normal (edges aside, where either face's
    // normal is right).
    normals_agree +=
        hit.normal.dot(w.signedDistance(hit.point + 1e-3 * hit.normal).gradient) > 0.999;
  }
  EXPECT_GT(hits, 300);
  EXPECT_GE(normals_agree, hits * 98 / 100) << prim.id;
  std::cout << prim.id << ": " << hits << " hits (worst |distance| at the hit " << worst_surface
            << " m, normal = face normal in " << normals_agree << "), " << misses << " misses, "
            << inside << " from inside\n";
}

INSTANTIATE_TEST_SUITE_P(Shapes, PerPrimitive, ::testing::Range(0, 7));

TEST(World, AnalyticRayHits) {
  World w(Aabb{Vector3d(-10, -10, 0), Vector3d(10, 10, 5)});
  w.add(make("cyl", Cylinder{Vector2d(5, 0), 1.0, 0.0, 2.0}));
  w.add(make("box", Box{Vector3d(0, 5, 1), Vector3d(2, 2, 2), 45 * kDeg}));
  w.add(make("ring", Ring{Vector3d(-5, 0, 2), Vector3d(1, 0, 0), 0.5, 0.1}));
  Gate g;
  g.center = Vector3d(0, -5, 2);
  g.yaw = 90 * kDeg;  // forward along +y
  g.inner_width = 2.0;
  g.inner_height = 1.0;
  g.bar_thickness = 0.1;
  g.bar_depth = 0.2;
  w.add(make("gate", g));
  const int floor = w.addFloor();
  auto hit = w.raycast(Vector3d(0, 0, 1), Vector3d(1, 0, 0), 20);
  EXPECT_TRUE(hit.hit);
  EXPECT_NEAR(hit.range, 4.0, 1e-12);
  EXPECT_EQ(hit.primitive, w.find("cyl"));
  EXPECT_NEAR((hit.normal - Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  // Onto the top cap.
  hit = w.raycast(Vector3d(5.5, 0, 4), Vector3d(0, 0, -1), 20);
  EXPECT_NEAR(hit.range, 2.0, 1e-12);
  EXPECT_NEAR((hit.normal - Vector3d(0, 0, 1)).norm(), 0.0, 1e-12);
  // The box turned by 45 degrees shows its edge at y = 5 - sqrt(2).
  hit = w.raycast(Vector3d(0, 0, 1), Vector3d(0, 1, 0), 20);
  EXPECT_NEAR(hit.range, 5.0 - std::sqrt(2.0), 1e-12);
  // The ring (R = 0.55, r = 0.05, axis x at (-5, 0, 2)): along the axis through the hole ...
  hit = w.raycast(Vector3d(-8, 0, 2), Vector3d(1, 0, 0), 20);
  EXPECT_FALSE(hit.hit && hit.primitive == w.find("ring"));
  // ... parallel to the axis through the tube's core circle: the tube's front at x = -5.05 ...
  hit = w.raycast(Vector3d(-8, 0, 2.55), Vector3d(1, 0, 0), 20);
  EXPECT_NEAR(hit.range, 2.95, 1e-9);
  EXPECT_NEAR((hit.normal - Vector3d(-1, 0, 0)).norm(), 0.0, 1e-6);
  // ... and in the ring's plane onto its outer rim at y = -0.6.
  hit = w.raycast(Vector3d(-5, -3, 2), Vector3d(0, 1, 0), 20);
  EXPECT_NEAR(hit.range, 2.4, 1e-9);
  // The gate: through the opening onto nothing but the far floor; into the left post bar.
  hit = w.raycast(Vector3d(0, -8, 2), Vector3d(0, 1, 0), 6);
  EXPECT_FALSE(hit.hit);
  hit = w.raycast(Vector3d(1.05, -8, 2), Vector3d(0, 1, 0), 6);
  EXPECT_NEAR(hit.range, 2.9, 1e-12);
  EXPECT_EQ(hit.primitive, w.find("gate"));
  // The floor, and max_range.
  hit = w.raycast(Vector3d(2, 2, 3), Vector3d(0, 0, -2), 20);
  EXPECT_NEAR(hit.range, 3.0, 1e-12);
  EXPECT_EQ(hit.primitive, floor);
  EXPECT_FALSE(w.raycast(Vector3d(2, 2, 3), Vector3d(0, 0, -1), 2.9).hit);
  EXPECT_FALSE(w.raycast(Vector3d(2, 2, 3), Vector3d(0, 0, 1), 100).hit);
  EXPECT_FALSE(w.raycast(Vector3d(2, 2, 3), Vector3d::Zero(), 100).hit);
}

TEST(World, TorusGrazingRays) {
  // Axis z, R = 0.55, r = 0.05: outer equator radius 0.6, top of the tube at z = 0.05.
  World w(Aabb{Vector3d(-5, -5, -5), Vector3d(5, 5, 5)});
  w.add(make("ring", Ring{Vector3d::Zero(), Vector3d(0, 0, 1), 0.5, 0.1}));
  const double R = 0.55, r = 0.05;
  for (double delta : {1e-2, 1e-3, 1e-5, 1e-7, 1e-9}) {
    for (double sign : {-1.0, 1.0}) {
      // Tangent to the outer equator in the ring's plane.
      const double y = 0.6 + sign * delta;
      RayHit hit = w.raycast(Vector3d(-3, y, 0), Vector3d(1, 0, 0), 10);
      if (sign > 0) {
        EXPECT_FALSE(hit.hit) << "y = 0.6 + " << delta;
      } else {
        ASSERT_TRUE(hit.hit) << "y = 0.6 - " << delta;
        EXPECT_NEAR(hit.range, 3 - std::sqrt(0.36 - y * y), 1e-6);
        EXPECT_LT(std::abs(w.signedDistance(hit.point).distance), 1e-6);
      }
      // Skimming the top of the tube along a diameter: z = r -+ delta.
      const double z = r + sign * delta;
      hit = w.raycast(Vector3d(-3, 0, z), Vector3d(1, 0, 0), 10);
      if (sign > 0) {
        EXPECT_FALSE(hit.hit) << "z = r + " << delta;
      } else {
        ASSERT_TRUE(hit.hit) << "z = r - " << delta;
        EXPECT_NEAR(hit.range, 3 - R - std::sqrt(r * r - (r - delta) * (r - delta)), 1e-6);
        EXPECT_LT(std::abs(w.signedDistance(hit.point).distance), 1e-6);
      }
      // Tangent to the inner equator (the hole's rim), from inside the hole outwards is a
      // chord of the tube; from the axis the tube is entered at rho = 0.5.
      hit = w.raycast(Vector3d(0, 0, sign * delta), Vector3d(1, 0, 0), 10);
      ASSERT_TRUE(hit.hit);
      EXPECT_NEAR(hit.range, R - std::sqrt(r * r - delta * delta), 1e-6);
    }
  }
  // Random near-tangent rays: through a surface point at height eps along a tangent.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 2 * std::numbers::pi), s(-1, 1);
  int hits = 0, misses = 0;
  for (int i = 0; i < 3000; ++i) {
    const double a = u(rng), b = u(rng);
    const Vector3d radial(std::cos(a), std::sin(a), 0);
    const Vector3d n = std::cos(b) * radial + std::sin(b) * Vector3d::UnitZ();
    const Vector3d p = R * radial + r * n;
    const Vector3d t = n.unitOrthogonal();
    const Vector3d dir = (std::cos(u(rng)) * t + std::sin(u(rng)) * n.cross(t)).normalized();
    const double eps = std::pow(10.0, -2.0 - 7.0 * (0.5 + 0.5 * s(rng))) * (s(rng) > 0 ? 1 : -1);
    const Vector3d o = p + eps * n - 2.0 * dir;
    if (w.signedDistance(o).distance <= 0) continue;
    const RayHit hit = w.raycast(o, dir, 4.0);
    if (hit.hit) {
      ++hits;
      EXPECT_LT(std::abs(w.signedDistance(hit.point).distance), 1e-6);
      EXPECT_GT(minDistanceAlong(w, o, dir, hit.range - 1e-6), -1e-9);
    } else {
      ++misses;
      EXPECT_GT(minDistanceAlong(w, o, dir, 4.0), -1e-6);
    }
  }
  std::cout << "grazing rays: " << hits << " hits, " << misses << " misses\n";
  EXPECT_GT(hits, 500);
  EXPECT_GT(misses, 200);
}

namespace {

// "<prefix><i>" (appending avoids GCC 12's -Wrestrict false positive on "literal" + string).
std::string name(const char* prefix, int i) {
  std::string s = prefix;
  s += std::to_string(i);
  return s;
}

// A cluttered world of every kind, seeded.
World clutter(std::uint32_t seed) {
  World w(Aabb{Vector3d(0, 0, 0), Vector3d(30, 30, 5)});
  w.addFloor();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> x(1.5, 28.5), z(0.5, 3), a(-3.2, 3.2), s(0.1, 1.0);
  for (int i = 0; i < 300; ++i)
    w.add(make(name("c", i), Cylinder{Vector2d(x(rng), x(rng)), 0.3 * s(rng), 0.0, z(rng)}));
  for (int i = 0; i < 60; ++i)
    w.add(make(name("b", i),
               Box{Vector3d(x(rng), x(rng), z(rng)), Vector3d(s(rng), s(rng), s(rng)), a(rng)}));
  for (int i = 0; i < 30; ++i)
    w.add(make(name("r", i),
               Ring{Vector3d(x(rng), x(rng), z(rng)), axisFromYawPitch(a(rng), 0.4 * a(rng)),
                    0.3 + s(rng) * 0.5, 0.05 + 0.1 * s(rng)}));
  for (int i = 0; i < 15; ++i) {
    Gate g;
    g.center = Vector3d(x(rng), x(rng), 1.0 + z(rng));
    g.yaw = a(rng);
    g.inner_width = 1 + s(rng);
    g.inner_height = 1 + s(rng);
    g.posts = i % 2 == 0;
    w.add(make(name("g", i), g));
  }
  w.add(make("big", Box{Vector3d(15, 15, 4.5), Vector3d(40, 2, 0.2), 0.3}));   // beyond the bounds
  w.add(make("out", Cylinder{Vector2d(-0.5, 10), 1.0, 0.0, 3.0}));             // beyond the bounds
  w.add(make("slab", Box{Vector3d(12, 18, 0.1), Vector3d(12, 9, 0.2), 0.0}));  // > 64 cells
  return w;
}

}  // namespace

TEST(World, GridWalkMatchesTestingEveryPrimitive) {
  const World w = clutter(3);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3, 33), z(0.1, 6);
  std::normal_distribution<double> g;
  int hits = 0;
  for (int i = 0; i < 6000; ++i) {
    const Vector3d o(u(rng), u(rng), z(rng));
    const Vector3d d(g(rng), g(rng), 0.3 * g(rng));
    const double range = i % 3 == 0 ? 1e9 : 12.0;
    const RayHit hit = w.raycast(o, d, range);
    RayHit best;
    for (int k = 0; k < w.size(); ++k) {
      const RayHit h = w.primitiveRaycast(k, o, d, range);
      if (h.hit && (!best.hit || h.range < best.range)) best = h;
    }
    ASSERT_EQ(hit.hit, best.hit) << o.transpose() << " -> " << d.transpose();
    if (!hit.hit) continue;
    ++hits;
    EXPECT_NEAR(hit.range, best.range, 1e-9);
    if (std::abs(hit.range - best.range) > 1e-9) continue;
    EXPECT_TRUE(hit.primitive == best.primitive || std::abs(hit.range - best.range) < 1e-12);
  }
  EXPECT_GT(hits, 1200);
  // The union's distance (bounding-sphere rejects) against the minimum over every primitive.
  for (int i = 0; i < 1500; ++i) {
    const Vector3d p(u(rng), u(rng), z(rng) - 1.0);
    double best = 1e18;
    for (int k = 0; k < w.size(); ++k) best = std::min(best, w.primitiveDistance(k, p).distance);
    EXPECT_EQ(w.signedDistance(p).distance, best);
  }
}

TEST(World, ViewRaysMatchTheWorldsRaycast) {
  // A frame's rays through the view's tiles against World::raycast: origins in the open, above
  // the clutter, inside a primitive and outside the bounds, turned cameras, directions off the
  // image and behind it, ranges beyond the build's (those two fall back).
  const World w = clutter(5);
  gpa::geometry::PinholeIntrinsics k;
  k.width = 157;  // not a multiple of the tile
  k.height = 118;
  k.fx = 90.0;
  k.fy = 95.0;
  k.cx = 80.3;
  k.cy = 57.8;
  const Vector3d inside = w.primitiveBounds(w.find("c0")).min.cwiseMax(Vector3d(0, 0, 0)) * 0.5 +
                          w.primitiveBounds(w.find("c0")).max * 0.5;
  const std::vector<Vector3d> origins{
      {2, 15, 1.2}, {15, 15, 4.8}, inside, {-2, 12, 1.0}, {15, 3, 0.4}};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ua(-3.2, 3.2);
  int hits = 0, rays = 0;
  for (std::size_t o = 0; o < origins.size(); ++o) {
    for (int turn = 0; turn < 3; ++turn) {
      // camera z forward, x right, y down, turned by a random yaw, pitch and roll
      const Eigen::Matrix3d R = (Eigen::AngleAxisd(ua(rng), Vector3d::UnitZ()) *
                                 Eigen::AngleAxisd(0.3 * ua(rng), Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(0.2 * ua(rng), Vector3d::UnitX()))
                                    .toRotationMatrix() *
                                (Eigen::Matrix3d() << 0, 0, 1, -1, 0, 0, 0, -1, 0).finished();
      const double build_range = turn == 2 ? 1e9 : 12.0;
      const ViewRays view(w, origins[o], R, k, build_range);
      for (int v = -2; v < k.height + 2; ++v)
        for (int u = -2; u < k.width + 2; ++u) {
          Vector3d d = R * Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
          if ((u + v) % 97 == 0) d = -d;  // behind the camera
          const double range = (u + 3 * v) % 13 == 0 ? 20.0 : (turn == 2 ? 1e9 : 12.0);
          const RayHit a = view.raycast(d, range), b = w.raycast(origins[o], d, range);
          ++rays;
          ASSERT_EQ(a.hit, b.hit) << "origin " << o << " turn " << turn << " pixel " << u << ", "
                                  << v;
          if (!a.hit) continue;
          ++hits;
          ASSERT_NEAR(a.range, b.range, 1e-9);
          if (a.primitive != b.primitive) {
            EXPECT_NEAR(a.range, b.range, 1e-12);  // a tie
            continue;
          }
          EXPECT_LT((a.point - b.point).norm(), 1e-9);
          EXPECT_LT((a.normal - b.normal).norm(), 1e-9);
        }
    }
  }
  EXPECT_GT(hits, rays / 3);
  // An empty view falls back to nothing; a view of an empty world hits nothing.
  EXPECT_FALSE(ViewRays().raycast(Vector3d::UnitX(), 10.0).hit);
  const World empty(Aabb{Vector3d(0, 0, 0), Vector3d(1, 1, 1)});
  EXPECT_FALSE(ViewRays(empty, Vector3d(0.5, 0.5, 0.5), Eigen::Matrix3d::Identity(), k, 10.0)
                   .raycast(Vector3d::UnitZ(), 10.0)
                   .hit);
}

TEST(World, RaycastCostPerRay) {
  // Not a timed test (budgets live in tests/bench): prints the cost of a 640 x 480 frame.
  const World w = clutter(3);
  const Vector3d o(2, 15, 1.2);
#ifdef NDEBUG
  const int W = 640, H = 480;  // a whole frame in optimised builds, a sixteenth otherwise
#else
  const int W = 160, H = 120;
#endif
  const double f = W / 2.0;  // 90 degrees horizontal field of view
  int hits = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const Vector3d d(f, -(u - W / 2 + 0.5), -(v - H / 2 + 0.5));
      hits += w.raycast(o, d, 10.0).hit;
    }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::cout << W << " x " << H << " rays in a world of " << w.size() << " primitives: " << s * 1e3
            << " ms, " << s * 1e9 / (W * H) << " ns per ray, " << hits << " hits\n";
  EXPECT_GT(hits, W * H / 4);
}

TEST(World, PassDetection) {
  World w(Aabb{Vector3d(-10, -10, 0), Vector3d(10, 10, 5)});
  const int ring = w.add(make("ring", Ring{Vector3d(0, 0, 2), Vector3d(1, 0, 0), 0.5, 0.1}));
  Gate g;
  g.center = Vector3d(5, 0, 1.5);
  g.yaw = 90 * kDeg;  // forward along +y, opening |x - 5| <= 1, |z - 1.5| <= 0.5
  g.inner_width = 2.0;
  g.inner_height = 1.0;
  const int gate = w.add(make("gate", g));
  const int cyl = w.add(make("cyl", Cylinder{Vector2d(-5, 0), 0.3, 0, 2}));

  Pass p = w.passes(ring, Vector3d(-1, 0, 2), Vector3d(1, 0.1, 2));
  EXPECT_TRUE(p.through);
  EXPECT_EQ(p.direction, 1);
  EXPECT_NEAR(p.clearance, 0.45, 1e-12);
  EXPECT_NEAR((p.point - Vector3d(0, 0.05, 2)).norm(), 0.0, 1e-12);
  p = w.passes(ring, Vector3d(1, 0, 2), Vector3d(-1, 0, 2));  // reversed
  EXPECT_TRUE(p.through);
  EXPECT_EQ(p.direction, -1);
  p = w.passes(ring, Vector3d(-1, 1, 2), Vector3d(1, 1, 2));  // beside
  EXPECT_FALSE(p.through);
  EXPECT_EQ(p.direction, 1);
  EXPECT_NEAR(p.clearance, -0.5, 1e-12);
  p = w.passes(ring, Vector3d(-1, 0, 2.55), Vector3d(1, 0, 2.55));  // through the tube
  EXPECT_FALSE(p.through);
  p = w.passes(ring, Vector3d(-1, 0, 2.3), Vector3d(1, 0, 2.3));  // 0.2 from the rim
  EXPECT_TRUE(p.through);
  EXPECT_TRUE(w.passes(ring, Vector3d(-1, 0, 2.3), Vector3d(1, 0, 2.3), 0.19).through);
  EXPECT_FALSE(w.passes(ring, Vector3d(-1, 0, 2.3), Vector3d(1, 0, 2.3), 0.21).through);
  EXPECT_EQ(w.passes(ring, Vector3d(-2, 0, 2), Vector3d(-1, 0, 2)).direction, 0);  // short
  // A crossing split at the plane counts once.
  EXPECT_EQ(w.passes(ring, Vector3d(-1, 0, 2), Vector3d(0, 0, 2)).direction, 1);
  EXPECT_EQ(w.passes(ring, Vector3d(0, 0, 2), Vector3d(1, 0, 2)).direction, 0);

  p = w.passes(gate, Vector3d(5.9, -1, 1.9), Vector3d(5.9, 1, 1.9));
  EXPECT_TRUE(p.through);
  EXPECT_EQ(p.direction, 1);
  EXPECT_NEAR(p.clearance, 0.1, 1e-12);
  EXPECT_FALSE(w.passes(gate, Vector3d(5.9, -1, 1.9), Vector3d(5.9, 1, 1.9), 0.2).through);
  p = w.passes(gate, Vector3d(6.05, 1, 1.5), Vector3d(6.05, -1, 1.5));  // the side bar, backwards
  EXPECT_FALSE(p.through);
  EXPECT_EQ(p.direction, -1);
  EXPECT_NEAR(p.clearance, -0.05, 1e-12);
  p = w.passes(gate, Vector3d(6.5, -1, 2.5), Vector3d(6.5, 1, 2.5));  // beside, off a corner
  EXPECT_NEAR(p.clearance, -std::sqrt(2.0) * 0.5, 1e-12);
  EXPECT_NEAR((w.forwardNormal(gate) - Vector3d(0, 1, 0)).norm(), 0.0, 1e-12);
  EXPECT_THROW(w.passes(cyl, Vector3d(-6, 0, 1), Vector3d(-4, 0, 1)), std::invalid_argument);
}

TEST(World, IsADistanceFieldAndValidatesPrimitives) {
  const World w = clutter(4);
  const gpa::traj::DistanceField& field = w;
  EXPECT_FALSE(field.timeVarying());
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 30);
  for (int i = 0; i < 100; ++i) {
    const Vector3d p(u(rng), u(rng), u(rng) / 6);
    const auto s = field.evaluate(p, 3.0);
    const auto d = w.signedDistance(p);
    EXPECT_EQ(s.distance, d.distance);
    EXPECT_EQ(s.gradient, d.gradient);
    EXPECT_TRUE(s.in_domain);
  }
  World empty;
  EXPECT_EQ(empty.signedDistance(Vector3d::Zero()).distance, gpa::traj::kFreeSpaceDistance);
  EXPECT_FALSE(empty.raycast(Vector3d::Zero(), Vector3d::UnitX(), 10).hit);

  World v(Aabb{Vector3d(0, 0, 0), Vector3d(1, 1, 1)});
  const auto message = [&v](Primitive p) {
    try {
      v.add(std::move(p));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message(make("c", Cylinder{Vector2d(0, 0), -1, 0, 1})),
            "cylinder 'c': radius must be positive");
  EXPECT_EQ(message(make("r", Ring{Vector3d::Zero(), Vector3d::Zero(), 0.5, 0.1})),
            "ring 'r': normal must not be zero");
  EXPECT_EQ(message(make("", Box{Vector3d::Zero(), Vector3d::Ones(), 0})),
            "box '': id must not be empty");
  EXPECT_EQ(message(make("b", Box{Vector3d::Zero(), Vector3d::Ones(), 0})), "");
  EXPECT_EQ(message(make("b", Box{Vector3d::Zero(), Vector3d::Ones(), 0})),
            "box 'b': duplicate id");
  // A ring's normal is stored normalised.
  message(make("r2", Ring{Vector3d::Zero(), Vector3d(0, 0, 3), 0.5, 0.1}));
  EXPECT_NEAR(std::get<Ring>(v.primitive(v.find("r2")).shape).normal.z(), 1.0, 1e-15);
}
