// The benchmarks' forest: a seeded 60 x 20 m strip of 750 pillars (0.625 per m^2, the paper's
// speed-keeping benchmark density) on a floor, looked along from its edge at (0, 0, 1).
#pragma once

#include <random>
#include <string>

#include "hardware/sim/world.hpp"

namespace gpa::bench {

inline sim::World forest() {
  sim::World w(sim::Aabb{Eigen::Vector3d(-5, -12, -1), Eigen::Vector3d(62, 12, 4)});
  w.addFloor();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(1.0, 61.0), uy(-10.0, 10.0), ur(0.1, 0.3);
  for (int i = 0; i < 750; ++i) {
    sim::Primitive p;
    p.id = "tree";
    p.id += std::to_string(i);
    p.color = Eigen::Vector3f(0.35f, 0.55f, 0.25f);
    const double x = ux(rng), y = uy(rng), r = ur(rng);
    p.shape = sim::Cylinder{Eigen::Vector2d(x, y), r, 0.0, 2.0};
    w.add(p);
  }
  return w;
}

}  // namespace gpa::bench
