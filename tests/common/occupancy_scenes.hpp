// Occupancy boxes for the mapping tests and gpa-bench, and brute-force signed distances to check
// the ESDF against (the convention of planner/map/esdf.hpp, in metres).
//   surfaceScene: the default local window (10 x 10 x 4 m at 0.1 m) holding voxelised surfaces,
//     as fused depth frames give them (thin shells, not solids): a floor, a wall and vertical
//     pillars, each sampled densely with seeded jitter and every sample marking its voxel;
//   randomOccupancy: independent voxels at a given density;
//   bruteForceSignedDistance: every voxel against every voxel of the other class (small boxes);
//   boundaryBruteForceSignedDistance: the same values against boundary voxels only (the window).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <vector>

#include "planner/map/voxel_box.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::test {

// The planner's default ESDF window: 100 x 100 x 40 voxels at 0.1 m, x, y in [-5, 5], z in [0, 4].
inline map::VoxelBox defaultEsdfWindow() {
  map::VoxelBox box;
  box.min_index = Eigen::Vector3i(-50, -50, 0);
  box.size = Eigen::Vector3i(100, 100, 40);
  box.resolution = 0.1;
  return box;
}

inline map::BinaryOccupancy emptyOccupancy(const map::VoxelBox& box) {
  map::BinaryOccupancy o;
  o.box = box;
  o.occupied.assign(box.count(), 0);
  return o;
}

// Marks the voxel holding world point p, if the box holds it.
inline void markPoint(map::BinaryOccupancy& o, const Eigen::Vector3d& p) {
  const Eigen::Vector3i i = map::voxelIndex(p, o.box.resolution);
  if (o.box.contains(i)) o.occupied[o.box.linear(i - o.box.min_index)] = 1;
}

// Floor, one wall and `pillars` vertical cylinders, as surfaces: points every r / 3 on each
// surface, jittered by up to +-r / 5 per axis (depth noise), each marking its voxel. The floor
// lies in the bottom layer; the wall stands at 3/4 of the box's x extent, turned by a seeded
// angle; the pillars (radius 0.15 to 0.45 m, full height) stand in the rest of the box.
inline map::BinaryOccupancy surfaceScene(const map::VoxelBox& box = defaultEsdfWindow(),
                                         unsigned seed = 1, int pillars = 6) {
  map::BinaryOccupancy o = emptyOccupancy(box);
  std::mt19937 rng(seed);
  const double r = box.resolution, step = r / 3.0;
  std::uniform_real_distribution<double> jitter(-0.2 * r, 0.2 * r), unit(0.0, 1.0);
  const Eigen::Vector3d lo = box.minCorner(), hi = box.maxCorner(), extent = hi - lo;
  auto mark = [&](const Eigen::Vector3d& p) {
    markPoint(o, p + Eigen::Vector3d(jitter(rng), jitter(rng), jitter(rng)));
  };
  // floor
  for (double x = lo.x(); x < hi.x(); x += step)
    for (double y = lo.y(); y < hi.y(); y += step) mark({x, y, lo.z() + 0.5 * r});
  // wall: 70 % of the y extent long, 75 % of the height
  const double angle = (unit(rng) - 0.5) * 0.8;
  const Eigen::Vector3d mid(lo.x() + 0.75 * extent.x(), lo.y() + 0.5 * extent.y(), 0.0);
  const Eigen::Vector3d along(std::sin(angle), std::cos(angle), 0.0);
  const double half_length = 0.35 * extent.y();
  for (double s = -half_length; s <= half_length; s += step)
    for (double z = lo.z(); z < lo.z() + 0.75 * extent.z(); z += step) {
      Eigen::Vector3d p = mid + s * along;
      p.z() = z;
      mark(p);
    }
  // pillars in x up to 60 % of the extent, away from the y faces
  for (int k = 0; k < pillars; ++k) {
    const double radius = 0.15 + 0.3 * unit(rng);
    const Eigen::Vector2d centre(lo.x() + 0.5 + (0.6 * extent.x() - 0.5) * unit(rng),
                                 lo.y() + 0.5 + (extent.y() - 1.0) * unit(rng));
    const int around = static_cast<int>(std::ceil(2.0 * std::numbers::pi * radius / step));
    for (int a = 0; a < around; ++a) {
      const double phi = 2.0 * std::numbers::pi * a / around;
      for (double z = lo.z(); z < hi.z(); z += step)
        mark({centre.x() + radius * std::cos(phi), centre.y() + radius * std::sin(phi), z});
    }
  }
  return o;
}

// Each voxel occupied with probability `density`, independently.
inline map::BinaryOccupancy randomOccupancy(const map::VoxelBox& box, double density,
                                            unsigned seed) {
  map::BinaryOccupancy o = emptyOccupancy(box);
  std::mt19937 rng(seed);
  std::bernoulli_distribution occupied(density);
  for (auto& v : o.occupied) v = occupied(rng) ? 1 : 0;
  return o;
}

// esdf.hpp's value at a voxel from the squared distance (voxel units) to the other class.
inline double signedFromSquared(bool occupied, double squared, double r, bool other_class_exists) {
  if (!other_class_exists)
    return occupied ? r - traj::kFreeSpaceDistance : traj::kFreeSpaceDistance;
  return occupied ? r - r * std::sqrt(squared) : r * std::sqrt(squared);
}

// Every voxel against every voxel of the other class: O(n^2), for boxes of a few thousand voxels.
inline std::vector<double> bruteForceSignedDistance(const map::BinaryOccupancy& o) {
  const Eigen::Vector3i n = o.box.size;
  std::vector<Eigen::Vector3i> occupied, free;
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x)
        (o.occupied[o.box.linear({x, y, z})] ? occupied : free).push_back({x, y, z});
  std::vector<double> d(o.box.count());
  for (int z = 0; z < n.z(); ++z)
    for (int y = 0; y < n.y(); ++y)
      for (int x = 0; x < n.x(); ++x) {
        const bool occ = o.occupied[o.box.linear({x, y, z})] != 0;
        const auto& other = occ ? free : occupied;
        long best = std::numeric_limits<long>::max();
        for (const auto& v : other)
          best = std::min(best, static_cast<long>((v - Eigen::Vector3i(x, y, z)).squaredNorm()));
        d[o.box.linear({x, y, z})] =
            signedFromSquared(occ, static_cast<double>(best), o.box.resolution, !other.empty());
      }
  return d;
}

// The same values, with each sign's search restricted to the other class's boundary voxels: the
// voxel of the other class nearest to a query always has a 6-neighbour of the query's class
// (a step of one voxel from it towards the query along an axis where they differ strictly
// decreases the distance, so that neighbour cannot be of the other class), so only occupied
// voxels with a free 6-neighbour (and free voxels with an occupied one) can be nearest.
// Squared distances in int16 (the box must have sum (n_i - 1)^2 < 2^15, as the window does):
//   free queries row by row, vectorised along x with a table of (x - x_b)^2;
//   occupied queries (few in surface scenes) one by one against the free boundary.
inline std::vector<float> boundaryBruteForceSignedDistance(const map::BinaryOccupancy& o) {
  const map::VoxelBox& box = o.box;
  const int nx = box.size.x(), ny = box.size.y(), nz = box.size.z();
  if ((nx - 1) * (nx - 1) + (ny - 1) * (ny - 1) + (nz - 1) * (nz - 1) >= 32767)
    throw std::invalid_argument("boundaryBruteForceSignedDistance: box too large for int16");
  auto at = [&](int x, int y, int z) { return o.occupied[box.linear({x, y, z})] != 0; };
  auto isBoundary = [&](int x, int y, int z) {
    const bool c = at(x, y, z);
    return (x > 0 && at(x - 1, y, z) != c) || (x + 1 < nx && at(x + 1, y, z) != c) ||
           (y > 0 && at(x, y - 1, z) != c) || (y + 1 < ny && at(x, y + 1, z) != c) ||
           (z > 0 && at(x, y, z - 1) != c) || (z + 1 < nz && at(x, y, z + 1) != c);
  };
  struct Voxels {
    std::vector<std::int16_t> x, y, z;
  } occ_boundary, free_boundary;
  std::size_t occupied = 0;
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        occupied += at(x, y, z);
        if (!isBoundary(x, y, z)) continue;
        Voxels& b = at(x, y, z) ? occ_boundary : free_boundary;
        b.x.push_back(static_cast<std::int16_t>(x));
        b.y.push_back(static_cast<std::int16_t>(y));
        b.z.push_back(static_cast<std::int16_t>(z));
      }
  std::vector<float> d(box.count());
  const double r = box.resolution;
  const bool mixed = occupied != 0 && occupied != box.count();
  if (!mixed) {
    for (std::size_t i = 0; i < d.size(); ++i)
      d[i] = static_cast<float>(signedFromSquared(o.occupied[i] != 0, 0.0, r, false));
    return d;
  }
  // free voxels: best[x] = min over occupied boundary voxels b of (x - x_b)^2 + (y - y_b)^2 + (z -
  // z_b)^2
  std::vector<std::int16_t> dx2(static_cast<std::size_t>(nx) * nx), best(nx);
  for (int b = 0; b < nx; ++b)
    for (int x = 0; x < nx; ++x) dx2[b * nx + x] = static_cast<std::int16_t>((x - b) * (x - b));
  const std::size_t nb = occ_boundary.x.size();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y) {
      std::fill(best.begin(), best.end(), std::numeric_limits<std::int16_t>::max());
      for (std::size_t k = 0; k < nb; ++k) {
        const int ey = y - occ_boundary.y[k], ez = z - occ_boundary.z[k];
        const auto eyz = static_cast<std::int16_t>(ey * ey + ez * ez);
        const std::int16_t* row = dx2.data() + occ_boundary.x[k] * nx;
        std::int16_t* bp = best.data();
        for (int x = 0; x < nx; ++x)
          bp[x] = std::min(bp[x], static_cast<std::int16_t>(row[x] + eyz));
      }
      for (int x = 0; x < nx; ++x)
        if (!at(x, y, z))
          d[box.linear({x, y, z})] =
              static_cast<float>(r * std::sqrt(static_cast<double>(best[x])));
    }
  // occupied voxels against the free boundary
  const std::size_t nf = free_boundary.x.size();
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x) {
        if (!at(x, y, z)) continue;
        std::int16_t m = std::numeric_limits<std::int16_t>::max();
        const std::int16_t* fx = free_boundary.x.data();
        const std::int16_t* fy = free_boundary.y.data();
        const std::int16_t* fz = free_boundary.z.data();
        for (std::size_t k = 0; k < nf; ++k) {
          const auto ex = static_cast<std::int16_t>(fx[k] - x),
                     ey = static_cast<std::int16_t>(fy[k] - y),
                     ez = static_cast<std::int16_t>(fz[k] - z);
          m = std::min(m, static_cast<std::int16_t>(ex * ex + ey * ey + ez * ez));
        }
        d[box.linear({x, y, z})] = static_cast<float>(r - r * std::sqrt(static_cast<double>(m)));
      }
  return d;
}

}  // namespace gpa::test
