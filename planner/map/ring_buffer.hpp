// The rolling window's indexing: a box of voxels that moves with the vehicle, stored in a fixed
// buffer indexed by each axis' global voxel index modulo the window size (as EGO-Planner's
// grid_map). Moving the window changes which global voxels the buffer holds, never where a voxel
// that stays is stored, so a move costs only the slabs that leave.
#pragma once

#include <Eigen/Core>
#include <cstddef>

#include "planner/map/voxel_box.hpp"

namespace gpa::map {

class RingBuffer {
 public:
  RingBuffer() = default;
  RingBuffer(const Eigen::Vector3i& size, double resolution) {
    window_.size = size;
    window_.resolution = resolution;
    setWindowMin(Eigen::Vector3i::Zero());
  }

  const VoxelBox& window() const { return window_; }
  void setWindowMin(const Eigen::Vector3i& min_index) {
    window_.min_index = min_index;
    for (int a = 0; a < 3; ++a) min_slot_(a) = slot(min_index(a), a);
  }
  bool inWindow(const Eigen::Vector3i& global) const { return window_.contains(global); }

  // Per-axis slot of a global index (valid for any index; it is the caller's job to ask only
  // for voxels inside the window).
  int slot(int global, int axis) const {
    const int n = window_.size(axis);
    const int m = global % n;
    return m < 0 ? m + n : m;
  }
  // Per-axis slot of a voxel inside the window: one compare instead of a modulo, since the slot
  // of min_index + k is min_slot + k wrapped once (this is the hot path of raycasting).
  int slotInWindow(int global, int axis) const {
    const int s = min_slot_(axis) + (global - window_.min_index(axis));
    return s >= window_.size(axis) ? s - window_.size(axis) : s;
  }
  std::size_t linearSlot(const Eigen::Vector3i& global) const {
    return static_cast<std::size_t>(slotInWindow(global.x(), 0)) +
           static_cast<std::size_t>(window_.size.x()) *
               (static_cast<std::size_t>(slotInWindow(global.y(), 1)) +
                static_cast<std::size_t>(window_.size.y()) *
                    static_cast<std::size_t>(slotInWindow(global.z(), 2)));
  }
  // The global index that a linear slot holds in the current window (inverse of linearSlot).
  Eigen::Vector3i globalOf(std::size_t linear_slot) const {
    const auto nx = static_cast<std::size_t>(window_.size.x()),
               ny = static_cast<std::size_t>(window_.size.y());
    const Eigen::Vector3i s(static_cast<int>(linear_slot % nx),
                            static_cast<int>((linear_slot / nx) % ny),
                            static_cast<int>(linear_slot / (nx * ny)));
    Eigen::Vector3i g;
    for (int a = 0; a < 3; ++a) {
      // the unique global index in [min, min + n) with that slot
      const int base = window_.min_index(a);
      g(a) = base + (s(a) - slot(base, a) + window_.size(a)) % window_.size(a);
    }
    return g;
  }

 private:
  VoxelBox window_;
  Eigen::Vector3i min_slot_ = Eigen::Vector3i::Zero();
};

}  // namespace gpa::map
