// The rolling local occupancy grid: log-odds fusion of depth frames by raycasting, in a window
// that moves with the vehicle (RingBuffer), with counting inflation and an optional virtual floor
// and ceiling. It is what the ESDF is computed from; unknown space counts as free for planning
// (as in EGO-Planner). Raycasting follows EGO-Planner's grid_map (plan_env/src/grid_map.cpp):
// each ray runs from its end back to the camera and stops early where other rays of the
// same frame have been; a ray ending in a voxel another ray already ends in is not traversed; each
// voxel gets one vote per frame, a hit if any ray of the frame ends in it. EGO-Planner stops at
// the first visited voxel, which on one frame leaves nearly half of the free space unknown; we
// stop after a short run of visited voxels (early_stop_run; planner/README.md, The map, has the
// measurements).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/map/ring_buffer.hpp"
#include "planner/map/voxel_box.hpp"

namespace gpa::map {

struct LocalGridConfig {
  // Window edge lengths (m), centred on the vehicle; rounded up to whole voxels. 10 x 10 x 4 m
  // covers a 5 m planning horizon and the 4.5 m visibility target in every horizontal direction.
  // (8 x 8 x 4 m holds 1.6 times fewer voxels, but forgets obstacles 1.75 m behind and 4 m aside:
  // the RC pilot's wandering course then meets gate posts the map has seen and dropped.)
  Eigen::Vector3d size = Eigen::Vector3d(10.0, 10.0, 4.0);
  double resolution = 0.1;  // m per voxel edge

  // Log-odds sensor model (EGO-Planner / Fast-Planner values). A voxel starts unknown (log-odds
  // 0, p = 0.5); each frame adds logit(prob_hit) or logit(prob_miss), clamped to
  // [logit(clamp_min), logit(clamp_max)].
  double prob_hit = 0.65;
  double prob_miss = 0.35;
  double clamp_min = 0.12;
  double clamp_max = 0.90;
  // Occupied when p > occupied_threshold. 0.6 lets one hit mark an unknown voxel (one frame, as
  // in gpa-plan, is enough to see an obstacle) while a voxel seen free needs four hits and one
  // seen occupied three misses. EGO-Planner uses 0.8 from a clamp_min start, i.e. six frames.
  double occupied_threshold = 0.6;

  // Raycasting.
  int pixel_skip = 2;      // every pixel_skip-th pixel in u and v (2: 76.8 k rays of 640 x 480)
  double min_range = 0.1;  // m; nearer returns are ignored (blind zone)
  double max_range = 4.5;  // m; farther returns clear free space up to max_range only
  // A ray stops after this many consecutive voxels already visited in the frame (1: EGO-Planner's
  // rule; 0: never, every ray marches to the camera).
  int early_stop_run = 3;
  // Voxels up to this far behind a return along its ray vote hit as well, unless the same frame
  // saw them free: a depth camera sees only the front of an obstacle, and the hidden half of a
  // pillar begins right behind its silhouette, where a path around it passes. 0 turns it off.
  double surface_thickness = 0.4;
  // Skip a ray whose end voxel another ray of the frame already ends in (EGO-Planner does so for
  // surface rays; here free-ending rays, at max range or the window face, are skipped too).
  // With early_stop_run = 0 and this false, the grid is the naive per-ray-marching peer.
  bool skip_shared_end_voxels = true;

  // Obstacle inflation (drone radius + safety margin): inflated() is true within this distance
  // of an occupied voxel centre (spherical kernel). The ESDF uses the raw occupancy, since the
  // optimiser adds the clearance itself.
  double inflation_radius = 0.3;

  // Optional virtual floor / ceiling (world z, m): voxels whose centre lies below the floor or
  // above the ceiling count as occupied, so the planner keeps off the ground and under a roof.
  std::optional<double> virtual_floor;
  std::optional<double> virtual_ceiling;
};

// Checks a config; empty when valid, else what is wrong ("resolution: must be positive").
std::string validate(const LocalGridConfig& config);

enum class VoxelState : std::uint8_t { kUnknown, kFree, kOccupied };

struct IntegrationStats {
  std::size_t rays = 0;  // rays cast (valid pixels after skipping and range checks)
  std::size_t voxels_traversed = 0;
  std::size_t voxels_updated = 0;  // voxels that got this frame's vote
  std::size_t newly_occupied = 0;
  std::size_t newly_freed = 0;
};

class LocalOccupancyGrid {
 public:
  // Throws std::invalid_argument when the config is invalid.
  explicit LocalOccupancyGrid(const LocalGridConfig& config = {});

  const LocalGridConfig& config() const { return config_; }
  const VoxelBox& window() const { return ring_.window(); }
  double resolution() const { return config_.resolution; }

  // Centres the window on `center`; voxels that leave it are forgotten (unknown again).
  void moveTo(const Eigen::Vector3d& center);
  // Clears everything (all unknown), keeping the window where it is.
  void clear();

  // Fuses one depth frame taken by `camera` on a body at `pose`. Throws std::invalid_argument
  // when the image size differs from the camera's, or the pose or intrinsics are invalid.
  IntegrationStats integrate(const geometry::DepthImage& depth, const geometry::CameraModel& camera,
                             const geometry::Pose& pose);
  // Marks voxels containing these world points occupied at full confidence (a prior map).
  // Points outside the window are ignored; returns how many fell inside.
  std::size_t markOccupied(const std::vector<Eigen::Vector3f>& points_world);

  // Queries by global voxel index or world point; outside the window: unknown / not occupied.
  VoxelState state(const Eigen::Vector3i& voxel) const;
  bool occupied(const Eigen::Vector3i& voxel) const;  // log-odds, floor and ceiling
  bool occupied(const Eigen::Vector3d& p) const {
    return occupied(voxelIndex(p, config_.resolution));
  }
  bool inflated(
      const Eigen::Vector3i& voxel) const;  // within inflation_radius of an occupied voxel
  bool inflated(const Eigen::Vector3d& p) const {
    return inflated(voxelIndex(p, config_.resolution));
  }
  float logOdds(const Eigen::Vector3i& voxel) const;

  // The window as a dense binary occupancy (floor and ceiling included): the ESDF's input. With
  // solid_layers >= 1, of the virtual floor's (ceiling's) layers only the solid_layers next to
  // the free layers are kept, and out.solid_below (solid_above) stands for the rest: the ESDF is
  // the same above the floor and below the ceiling, for fewer voxels (the window reaches 1 m
  // below the floor when the drone flies 1 m up). Otherwise the whole window, no half-spaces.
  void extractOccupancy(BinaryOccupancy& out, int solid_layers = 0) const;
  // Occupied voxel centres in the window (log-odds only, without floor and ceiling).
  std::vector<Eigen::Vector3f> occupiedVoxelCenters() const;
  // The window's voxels (global indices) in one state, from log-odds (not the virtual floor and
  // ceiling): with markOccupied and markFree, what it takes to rebuild the grid's three states.
  std::vector<Eigen::Vector3i> voxels(VoxelState state) const;
  // Marks voxels (global indices) seen free, as a saved grid had them; occupied ones lose their
  // occupancy. Returns how many fell in the window.
  std::size_t markFree(const std::vector<Eigen::Vector3i>& voxels);

 private:
  struct Ray {
    Eigen::Vector3d end;  // voxel coordinates (world / resolution), inside the window
    bool hit;       // the ray ends on a surface (else it ends free, at max range or the window)
    bool traverse;  // false: another ray already ends in the same voxel (EGO's skip)
  };

  bool occupiedLogOdds(float l) const { return l > occupied_log_odds_; }
  bool virtualSolid(int z_index) const;
  void applyInflation(const Eigen::Vector3i& voxel, int delta);
  void forgetSlot(std::size_t slot);
  // Marks a voxel visited this frame with a vote; false if it already had one.
  bool vote(std::size_t slot, bool hit);
  void castRay(const Ray& ray, const Eigen::Vector3d& camera, IntegrationStats& stats);
  void thickenSurface(const Ray& ray, const Eigen::Vector3d& camera, double thickness_voxels);
  // Unit-depth rays (x, y, 1, norm) of the pixels used, cached per intrinsics and pixel_skip.
  const std::vector<Eigen::Vector4d>& pixelRays(const geometry::PinholeIntrinsics& k);

  LocalGridConfig config_;
  RingBuffer ring_;
  float log_hit_, log_miss_, log_min_, log_max_, occupied_log_odds_;
  std::vector<float> log_odds_;
  std::vector<std::uint16_t> inflation_count_;  // occupied voxels whose kernel covers this one
  std::vector<std::uint8_t> stamp_;             // 2 * frame + (hit ? 1 : 0) of the last vote
  std::vector<std::uint8_t> known_;             // 1 once observed (else unknown)
  int frame_ = 0;                               // 1..127, see integrate()
  std::vector<Eigen::Vector3i> kernel_;         // inflation offsets, |o| r <= inflation_radius
  int kernel_reach_ = 0;                        // largest |o| component, voxels
  std::vector<std::size_t> touched_;            // slots voted on in this frame
  std::vector<Ray> rays_;
  std::vector<Eigen::Vector4d> pixel_rays_;
  geometry::PinholeIntrinsics pixel_rays_key_;
  int pixel_rays_skip_ = 0;
};

}  // namespace gpa::map
