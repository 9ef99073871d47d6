// Voxel indexing shared by the local grid, the ESDF and the global map's conversions.
// Voxel i (per axis) covers [i r, (i + 1) r) of the world, its centre at (i + 0.5) r, where r is
// the resolution; indices are global (world-anchored), so a rolling window keeps every voxel's
// index as it moves.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

namespace gpa::map {

inline Eigen::Vector3i voxelIndex(const Eigen::Vector3d& p, double resolution) {
  return {static_cast<int>(std::floor(p.x() / resolution)),
          static_cast<int>(std::floor(p.y() / resolution)),
          static_cast<int>(std::floor(p.z() / resolution))};
}

inline Eigen::Vector3d voxelCenter(const Eigen::Vector3i& i, double resolution) {
  return (i.cast<double>().array() + 0.5).matrix() * resolution;
}

// An axis-aligned box of voxels: global index of its minimum corner and its size in voxels.
struct VoxelBox {
  Eigen::Vector3i min_index = Eigen::Vector3i::Zero();
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  double resolution = 0.1;

  std::size_t count() const {
    return static_cast<std::size_t>(size.x()) * static_cast<std::size_t>(size.y()) *
           static_cast<std::size_t>(size.z());
  }
  bool contains(const Eigen::Vector3i& i) const {
    return (i.array() >= min_index.array()).all() && (i.array() < (min_index + size).array()).all();
  }
  // Linear index of a voxel in the box, x fastest: x + nx (y + ny z), in box-local coordinates.
  std::size_t linear(const Eigen::Vector3i& local) const {
    return static_cast<std::size_t>(local.x()) +
           static_cast<std::size_t>(size.x()) *
               (static_cast<std::size_t>(local.y()) +
                static_cast<std::size_t>(size.y()) * static_cast<std::size_t>(local.z()));
  }
  // World coordinates of the box's outer faces.
  Eigen::Vector3d minCorner() const { return min_index.cast<double>() * resolution; }
  Eigen::Vector3d maxCorner() const { return (min_index + size).cast<double>() * resolution; }
};

// A dense binary occupancy over a box, x fastest (VoxelBox::linear): the ESDF's input.
struct BinaryOccupancy {
  VoxelBox box;
  std::vector<std::uint8_t> occupied;  // box.count() entries, 1 = occupied, 0 = free or unknown
  // Solid half-spaces that continue the box's lowest / highest layers (a virtual floor or ceiling
  // whose deeper layers were left out): below solid_below (above solid_above), world z in m, all
  // is obstacle. Each is the centre height of the outermost solid layer kept in the box.
  std::optional<double> solid_below, solid_above;
};

}  // namespace gpa::map
