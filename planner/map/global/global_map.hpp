// The global map: an OctoMap OcTree in the world frame, fed at a low rate and off the hot path
// from the depth frames' points after PCL voxel-grid downsampling. It serves the 3D view (its
// occupied voxels, decimated) and map export (.bt), and can start from a prior map. OctoMap and
// PCL stay inside global_map.cpp (pimpl), so this header is cheap to include.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <iosfwd>
#include <memory>
#include <vector>

namespace gpa::map {

struct GlobalMapConfig {
  double resolution = 0.1;       // m, OcTree leaf size
  double downsample_leaf = 0.1;  // m, PCL VoxelGrid leaf applied to each scan before insertion
  double max_range = 4.5;        // m, rays longer than this are truncated (free up to the range)
  double prob_hit = 0.7;         // OctoMap sensor model (its defaults)
  double prob_miss = 0.4;
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  double occupancy_threshold = 0.5;
};

struct DisplayVoxel {
  Eigen::Vector3f center;
  float size;  // edge length, m (a power-of-two multiple of the resolution after decimation)
};

class GlobalMap {
 public:
  explicit GlobalMap(const GlobalMapConfig& config = {});
  ~GlobalMap();
  GlobalMap(GlobalMap&&) noexcept;
  GlobalMap& operator=(GlobalMap&&) noexcept;

  struct InsertStats {
    std::size_t input_points = 0;
    std::size_t inserted_points = 0;  // after voxel-grid downsampling
  };
  // One scan: world points seen from `origin` (the camera centre): downsampled, then inserted
  // with OctoMap's raycasting (free along each ray, occupied at its end).
  InsertStats insertScan(const std::vector<Eigen::Vector3f>& points_world,
                         const Eigen::Vector3d& origin);
  // Prior points marked occupied directly (no raycasting), e.g. from a PCD file.
  void insertOccupied(const std::vector<Eigen::Vector3f>& points_world);

  // OctoMap's binary format (.bt), readable by octovis and OcTree::readBinary.
  void writeBinary(std::ostream& out) const;
  // Reads a .bt stream; throws std::runtime_error saying what is wrong.
  static GlobalMap readBinary(std::istream& in);

  std::size_t occupiedCount() const;  // occupied leaves
  double resolution() const;
  bool isOccupied(const Eigen::Vector3d& p) const;  // false for free and unknown
  std::vector<Eigen::Vector3f> occupiedVoxelCenters()
      const;  // every occupied leaf, full resolution
  // The occupied voxels for display, at most max_voxels: the finest tree depth whose occupied
  // voxel count fits (an inner node counts as occupied when any child is).
  std::vector<DisplayVoxel> occupiedForDisplay(std::size_t max_voxels) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpa::map
