#include "planner/map/occupancy_grid.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace gpa::map {
namespace {

float logit(double p) { return static_cast<float>(std::log(p / (1.0 - p))); }

bool inOpenUnit(double p) { return std::isfinite(p) && p > 0.0 && p < 1.0; }

}  // namespace

std::string validate(const LocalGridConfig& c) {
  if (!(std::isfinite(c.resolution) && c.resolution > 0.0)) return "resolution: must be positive";
  for (int a = 0; a < 3; ++a) {
    if (!(std::isfinite(c.size(a)) && c.size(a) >= c.resolution))
      return "size: every edge must be at least one voxel";
  }
  if (!(c.size.array() / c.resolution).allFinite() ||
      (c.size.array() / c.resolution).prod() > 2e8) {
    return "size: more than 2e8 voxels";
  }
  if (!inOpenUnit(c.prob_hit) || c.prob_hit <= 0.5) return "prob_hit: must lie in (0.5, 1)";
  if (!inOpenUnit(c.prob_miss) || c.prob_miss >= 0.5) return "prob_miss: must lie in (0, 0.5)";
  if (!inOpenUnit(c.clamp_min) || c.clamp_min >= 0.5) return "clamp_min: must lie in (0, 0.5)";
  if (!inOpenUnit(c.clamp_max) || c.clamp_max <= 0.5) return "clamp_max: must lie in (0.5, 1)";
  if (!(c.occupied_threshold >= 0.5 && c.occupied_threshold < c.clamp_max)) {
    return "occupied_threshold: must lie in [0.5, clamp_max)";
  }
  if (c.pixel_skip < 1) return "pixel_skip: must be at least 1";
  if (c.early_stop_run < 0) return "early_stop_run: must not be negative";
  if (!(std::isfinite(c.min_range) && c.min_range >= 0.0)) return "min_range: must not be negative";
  if (!(std::isfinite(c.max_range) && c.max_range > c.min_range))
    return "max_range: must exceed min_range";
  if (!(std::isfinite(c.inflation_radius) && c.inflation_radius >= 0.0))
    return "inflation_radius: must not be negative";
  if (!(std::isfinite(c.surface_thickness) && c.surface_thickness >= 0.0 &&
        c.surface_thickness <= 2.0)) {
    return "surface_thickness: must lie in [0, 2] m";
  }
  if (c.inflation_radius > 16.0 * c.resolution) return "inflation_radius: at most 16 voxels";
  if (c.virtual_floor && !std::isfinite(*c.virtual_floor))
    return "virtual_floor: not a finite number";
  if (c.virtual_ceiling && !std::isfinite(*c.virtual_ceiling))
    return "virtual_ceiling: not a finite number";
  if (c.virtual_floor && c.virtual_ceiling && !(*c.virtual_ceiling > *c.virtual_floor)) {
    return "virtual_ceiling: must lie above virtual_floor";
  }
  return {};
}

LocalOccupancyGrid::LocalOccupancyGrid(const LocalGridConfig& config) : config_(config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("local grid config: " + e);
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a)
    n(a) = std::max(1, static_cast<int>(std::ceil(config.size(a) / config.resolution - 1e-9)));
  ring_ = RingBuffer(n, config.resolution);
  log_hit_ = logit(config.prob_hit);
  log_miss_ = logit(config.prob_miss);
  log_min_ = logit(config.clamp_min);
  log_max_ = logit(config.clamp_max);
  occupied_log_odds_ = logit(config.occupied_threshold);
  const std::size_t count = ring_.window().count();
  log_odds_.assign(count, 0.0f);
  inflation_count_.assign(count, 0);
  stamp_.assign(count, 0);
  known_.assign(count, 0);
  frame_ = 0;
  const int r = static_cast<int>(std::floor(config.inflation_radius / config.resolution + 1e-9));
  const double r2 = (config.inflation_radius / config.resolution) *
                        (config.inflation_radius / config.resolution) +
                    1e-9;
  for (int z = -r; z <= r; ++z)
    for (int y = -r; y <= r; ++y)
      for (int x = -r; x <= r; ++x)
        if (x * x + y * y + z * z <= r2) kernel_.emplace_back(x, y, z);
  kernel_reach_ = r;
  ring_.setWindowMin(voxelIndex(Eigen::Vector3d::Zero(), config.resolution) - n / 2);
}

void LocalOccupancyGrid::clear() {
  std::fill(log_odds_.begin(), log_odds_.end(), 0.0f);
  std::fill(inflation_count_.begin(), inflation_count_.end(), std::uint16_t{0});
  std::fill(stamp_.begin(), stamp_.end(), std::uint8_t{0});
  std::fill(known_.begin(), known_.end(), std::uint8_t{0});
}

void LocalOccupancyGrid::forgetSlot(std::size_t slot) {
  log_odds_[slot] = 0.0f;
  stamp_[slot] = 0;
  known_[slot] = 0;
  inflation_count_[slot] = 0;
}

void LocalOccupancyGrid::applyInflation(const Eigen::Vector3i& voxel, int delta) {
  for (const Eigen::Vector3i& o : kernel_) {
    const Eigen::Vector3i n = voxel + o;
    if (ring_.inWindow(n)) {
      std::uint16_t& c = inflation_count_[ring_.linearSlot(n)];
      c = static_cast<std::uint16_t>(c + delta);
    }
  }
}

void LocalOccupancyGrid::moveTo(const Eigen::Vector3d& center) {
  const VoxelBox old = ring_.window();
  const Eigen::Vector3i new_min = voxelIndex(center, config_.resolution) - old.size / 2;
  if (new_min == old.min_index) return;
  const Eigen::Vector3i shift = new_min - old.min_index;
  if ((shift.array().abs() >= old.size.array()).any()) {  // nothing stays
    clear();
    ring_.setWindowMin(new_min);
    return;
  }
  // The leaving voxels, as three disjoint slabs: x outside the new range; x inside and y
  // outside; x and y inside and z outside.
  const Eigen::Vector3i old_max = old.min_index + old.size;  // exclusive
  const Eigen::Vector3i new_max = new_min + old.size;
  auto insideNew = [&](int v, int a) { return v >= new_min(a) && v < new_max(a); };
  std::vector<Eigen::Vector3i> leaving;
  for (int z = old.min_index.z(); z < old_max.z(); ++z)
    for (int y = old.min_index.y(); y < old_max.y(); ++y)
      for (int x = old.min_index.x(); x < old_max.x(); ++x) {
        if (insideNew(x, 0) && insideNew(y, 1) && insideNew(z, 2)) {
          // skip the staying run along x quickly
          x = std::min(new_max.x(), old_max.x()) - 1;
          continue;
        }
        leaving.emplace_back(x, y, z);
      }
  // Take the leaving occupied voxels' inflation off the voxels that stay.
  for (const Eigen::Vector3i& g : leaving) {
    if (occupiedLogOdds(log_odds_[ring_.linearSlot(g)])) applyInflation(g, -1);
  }
  std::vector<std::size_t> slots;
  slots.reserve(leaving.size());
  for (const Eigen::Vector3i& g : leaving) slots.push_back(ring_.linearSlot(g));
  for (std::size_t s : slots) forgetSlot(s);
  ring_.setWindowMin(new_min);
  // The entering voxels (the same slots) start unknown; their inflation counts come from the
  // occupied voxels that stayed, of which only those within the kernel's reach of the entering
  // side can contribute: scan that band of the staying box, not every entering voxel's kernel.
  const int reach = kernel_reach_;
  Eigen::Vector3i stay_min, stay_max, band_lo, band_hi;  // band: v < band_lo or v >= band_hi
  for (int a = 0; a < 3; ++a) {
    stay_min(a) = std::max(old.min_index(a), new_min(a));
    stay_max(a) = std::min(old_max(a), new_max(a));
    band_lo(a) = new_min(a) < old.min_index(a) ? stay_min(a) + reach : stay_min(a);
    band_hi(a) = new_max(a) > old_max(a) ? stay_max(a) - reach : stay_max(a);
  }
  auto inBand = [&](int v, int a) { return v < band_lo(a) || v >= band_hi(a); };
  auto entering = [&](const Eigen::Vector3i& n) {
    return (n.array() >= new_min.array()).all() && (n.array() < new_max.array()).all() &&
           !((n.array() >= old.min_index.array()).all() && (n.array() < old_max.array()).all());
  };
  for (int z = stay_min.z(); z < stay_max.z(); ++z)
    for (int y = stay_min.y(); y < stay_max.y(); ++y) {
      const bool whole_row = inBand(z, 2) || inBand(y, 1);
      for (int x = stay_min.x(); x < stay_max.x(); ++x) {
        if (!whole_row && !inBand(x, 0)) {
          x = std::max(x, band_hi.x() - 1);  // jump over the row's interior
          continue;
        }
        const Eigen::Vector3i v(x, y, z);
        if (!occupiedLogOdds(log_odds_[ring_.linearSlot(v)])) continue;
        for (const Eigen::Vector3i& o : kernel_) {
          const Eigen::Vector3i n = v + o;
          if (entering(n)) ++inflation_count_[ring_.linearSlot(n)];
        }
      }
    }
}

bool LocalOccupancyGrid::vote(std::size_t slot, bool hit) {
  if ((stamp_[slot] >> 1) == frame_) return false;
  stamp_[slot] = static_cast<std::uint8_t>(2 * frame_ + (hit ? 1 : 0));
  touched_.push_back(slot);
  return true;
}

namespace {

// floor() without the libm call that baseline x86-64 (no SSE4.1 round) makes of std::floor:
// this is on the per-ray path.
inline int floorToInt(double x) {
  const int i = static_cast<int>(x);
  return i - (x < i ? 1 : 0);
}

inline Eigen::Vector3i floorVoxel(const Eigen::Vector3d& p) {
  return {floorToInt(p.x()), floorToInt(p.y()), floorToInt(p.z())};
}

// Amanatides-Woo traversal of the voxels the segment a -> b (voxel coordinates) crosses after the
// one a lies in, specialised for the ring: the linear slot moves by a fixed stride per step, and
// the ring's wrap and the window's face are count-downs per axis, set up once per segment.
// visit(slot) returns false to stop; returns the voxels visited. (The hot path of raycasting.)
template <typename Visit>
std::size_t marchRing(const RingBuffer& ring, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                      Visit visit) {
  const VoxelBox& w = ring.window();
  const Eigen::Vector3d dir = b - a;
  const Eigen::Vector3i v = floorVoxel(a);
  if (!w.contains(v)) return 0;
  int steps_left = (floorVoxel(b) - v).cwiseAbs().sum();
  const std::ptrdiff_t stride[3] = {1, w.size.x(),
                                    static_cast<std::ptrdiff_t>(w.size.x()) * w.size.y()};
  std::ptrdiff_t delta[3], wrap_jump[3];
  int to_face[3], to_wrap[3];
  double t_max[3], t_delta[3];
  for (int k = 0; k < 3; ++k) {
    const int local = v(k) - w.min_index(k), slot = ring.slotInWindow(v(k), k), n = w.size(k);
    const int step = dir(k) > 0.0 ? 1 : (dir(k) < 0.0 ? -1 : 0);
    delta[k] = step * stride[k];
    wrap_jump[k] = -step * n * stride[k];
    to_face[k] = step > 0 ? n - 1 - local : local;  // steps before leaving the window
    to_wrap[k] = step > 0 ? n - 1 - slot : slot;    // steps before the slot wraps around
    if (step == 0) {
      t_delta[k] = t_max[k] = std::numeric_limits<double>::infinity();
    } else {
      t_delta[k] = 1.0 / std::abs(dir(k));
      t_max[k] = (step > 0 ? v(k) + 1.0 - a(k) : a(k) - v(k)) * t_delta[k];
    }
  }
  std::ptrdiff_t linear = static_cast<std::ptrdiff_t>(ring.linearSlot(v));
  std::size_t visited = 0;
  for (; steps_left > 0; --steps_left) {
    // the axis whose face comes first (written for conditional moves, not branches)
    const bool y_first = t_max[1] < t_max[0];
    int k = y_first ? 1 : 0;
    k = t_max[2] < (y_first ? t_max[1] : t_max[0]) ? 2 : k;
    if (t_max[k] > 1.0 || --to_face[k] < 0) break;  // at b, or out of the window
    t_max[k] += t_delta[k];
    linear += delta[k];
    if (--to_wrap[k] < 0) {
      linear += wrap_jump[k];
      to_wrap[k] = w.size(k) - 1;
    }
    ++visited;
    if (!visit(static_cast<std::size_t>(linear))) break;
  }
  return visited;
}

}  // namespace

void LocalOccupancyGrid::castRay(const Ray& ray, const Eigen::Vector3d& camera,
                                 IntegrationStats& stats) {
  // The ray's own end voxel already has its vote (integrate); each voxel after it gets a miss,
  // and a run of early_stop_run voxels that other rays of the frame visited stops the ray.
  const int stop_run = config_.early_stop_run;
  int run = 0;
  stats.voxels_traversed += 1 + marchRing(ring_, ray.end, camera, [&](std::size_t slot) {
                              if (vote(slot, false)) {
                                run = 0;
                                return true;
                              }
                              return !(stop_run > 0 && ++run >= stop_run);
                            });
}

void LocalOccupancyGrid::thickenSurface(const Ray& ray, const Eigen::Vector3d& camera,
                                        double thickness) {
  const Eigen::Vector3d beyond = ray.end + (ray.end - camera).normalized() * thickness;
  marchRing(ring_, ray.end, beyond, [&](std::size_t slot) {
    vote(slot, true);  // no effect where this frame already voted
    return true;
  });
}

const std::vector<Eigen::Vector4d>& LocalOccupancyGrid::pixelRays(
    const geometry::PinholeIntrinsics& k) {
  const bool same = pixel_rays_key_.width == k.width && pixel_rays_key_.height == k.height &&
                    pixel_rays_key_.fx == k.fx && pixel_rays_key_.fy == k.fy &&
                    pixel_rays_key_.cx == k.cx && pixel_rays_key_.cy == k.cy &&
                    pixel_rays_skip_ == config_.pixel_skip && !pixel_rays_.empty();
  if (!same) {
    pixel_rays_.clear();
    for (int v = 0; v < k.height; v += config_.pixel_skip) {
      for (int u = 0; u < k.width; u += config_.pixel_skip) {
        const Eigen::Vector3d d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
        pixel_rays_.emplace_back(d.x(), d.y(), d.z(), d.norm());
      }
    }
    pixel_rays_key_ = k;
    pixel_rays_skip_ = config_.pixel_skip;
  }
  return pixel_rays_;
}

IntegrationStats LocalOccupancyGrid::integrate(const geometry::DepthImage& depth,
                                               const geometry::CameraModel& camera,
                                               const geometry::Pose& pose) {
  if (const std::string e = geometry::validate(camera.intrinsics); !e.empty())
    throw std::invalid_argument("camera." + e);
  if (const std::string e = geometry::validate(pose); !e.empty())
    throw std::invalid_argument("pose." + e);
  if (!camera.body_from_camera.matrix().allFinite())
    throw std::invalid_argument("camera.T_body_camera: not finite");
  if (depth.width != camera.intrinsics.width || depth.height != camera.intrinsics.height ||
      depth.depth.size() !=
          static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)) {
    throw std::invalid_argument("depth image is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + ", the camera is " +
                                std::to_string(camera.intrinsics.width) + " x " +
                                std::to_string(camera.intrinsics.height));
  }
  IntegrationStats stats;
  // Frame numbers 1..127 in a byte (a small stamp array stays in cache); every 127 frames the
  // stamps are cleared so that no old stamp can match a new frame.
  if (++frame_ > 127) {
    std::fill(stamp_.begin(), stamp_.end(), std::uint8_t{0});
    frame_ = 1;
  }
  touched_.clear();
  rays_.clear();
  const Eigen::Isometry3d world_from_camera = pose.worldFromBody() * camera.body_from_camera;
  const Eigen::Vector3d origin = world_from_camera.translation();
  const double inv_res = 1.0 / config_.resolution;
  // The window in voxel coordinates, shrunk by a hair so that clipped ends floor inside it.
  const Eigen::Vector3d lo = ring_.window().min_index.cast<double>().array() + 1e-6;
  const Eigen::Vector3d hi =
      (ring_.window().min_index + ring_.window().size).cast<double>().array() - 1e-6;
  const Eigen::Vector3d o = origin * inv_res;
  // Rays in voxel units: end = o + z * (R d) / resolution for the unit-depth pixel ray d.
  const Eigen::Matrix3d rotation = world_from_camera.linear() * inv_res;
  const std::vector<Eigen::Vector4d>& pixel_rays = pixelRays(camera.intrinsics);
  const int skip = config_.pixel_skip;
  std::size_t ray_index = 0;
  for (int v = 0; v < depth.height; v += skip) {
    const float* row =
        depth.depth.data() + static_cast<std::size_t>(v) * static_cast<std::size_t>(depth.width);
    for (int u = 0; u < depth.width; u += skip, ++ray_index) {
      double z = row[u];
      if (!(z > 0.0) || !std::isfinite(z)) continue;  // no return: no information
      const Eigen::Vector4d& pr = pixel_rays[ray_index];
      const double range = z * pr.w();
      if (range < config_.min_range) continue;
      bool hit = true;
      if (range > config_.max_range) {  // clear free space up to the reliable range only
        z *= config_.max_range / range;
        hit = false;
      }
      const Eigen::Vector3d d = z * (rotation * pr.head<3>());
      Eigen::Vector3d e = o + d;
      if (!((e.array() >= lo.array()).all() && (e.array() <= hi.array()).all())) {
        // Clip the segment o -> e to the window (slab method): free up to the window's face.
        double t0 = 0.0, t1 = 1.0;
        for (int a = 0; a < 3 && t0 <= t1; ++a) {
          if (d(a) == 0.0) {
            if (o(a) < lo(a) || o(a) > hi(a)) t1 = -1.0;
            continue;
          }
          double ta = (lo(a) - o(a)) / d(a), tb = (hi(a) - o(a)) / d(a);
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
        }
        if (t0 > t1) continue;
        e = o + t1 * d;
        hit = false;
      }
      ++stats.rays;
      // Surfaces vote first (here), so that no ray of this frame clears a voxel another ray
      // ends in; a hit ray whose end voxel another ray already claimed is not kept for
      // traversal (EGO-Planner's skip).
      if (hit) {
        if (!vote(ring_.linearSlot(floorVoxel(e)), true) && config_.skip_shared_end_voxels)
          continue;
      }
      rays_.push_back({e, hit, true});
    }
  }
  // Free-ending rays (max range, window face) in a second round, after every surface has voted:
  // one per end voxel, like the surface rays. Every kept ray's end voxel then has its vote.
  for (Ray& r : rays_) {
    if (r.hit) continue;
    r.traverse =
        vote(ring_.linearSlot(floorVoxel(r.end)), false) || !config_.skip_shared_end_voxels;
  }
  for (const Ray& r : rays_) {
    if (r.traverse) castRay(r, o, stats);
  }
  // Surfaces have depth: the voxels just behind a return, along its ray, vote hit too, unless
  // this frame saw them free. (A pillar's hidden half begins right behind its silhouette.)
  if (config_.surface_thickness > 0.0) {
    for (const Ray& r : rays_) {
      if (r.hit && r.traverse) thickenSurface(r, o, config_.surface_thickness * inv_res);
    }
  }
  // One vote per voxel: apply it, and keep the inflation counts in step with occupancy changes.
  for (std::size_t slot : touched_) {
    const bool hit = (stamp_[slot] & 1u) != 0;
    known_[slot] = 1;
    const float before = log_odds_[slot];
    const float after = std::clamp(before + (hit ? log_hit_ : log_miss_), log_min_, log_max_);
    log_odds_[slot] = after;
    const bool was = occupiedLogOdds(before), is = occupiedLogOdds(after);
    if (was != is) {
      applyInflation(ring_.globalOf(slot), is ? 1 : -1);
      ++(is ? stats.newly_occupied : stats.newly_freed);
    }
  }
  stats.voxels_updated = touched_.size();
  return stats;
}

std::size_t LocalOccupancyGrid::markOccupied(const std::vector<Eigen::Vector3f>& points_world) {
  std::size_t inside = 0;
  for (const Eigen::Vector3f& p : points_world) {
    if (!p.allFinite()) continue;
    const Eigen::Vector3i v = voxelIndex(p.cast<double>(), config_.resolution);
    if (!ring_.inWindow(v)) continue;
    ++inside;
    const std::size_t slot = ring_.linearSlot(v);
    if (!occupiedLogOdds(log_odds_[slot])) applyInflation(v, 1);
    log_odds_[slot] = log_max_;
    known_[slot] = 1;
  }
  return inside;
}

std::size_t LocalOccupancyGrid::markFree(const std::vector<Eigen::Vector3i>& voxels) {
  std::size_t inside = 0;
  for (const Eigen::Vector3i& v : voxels) {
    if (!ring_.inWindow(v)) continue;
    ++inside;
    const std::size_t slot = ring_.linearSlot(v);
    if (occupiedLogOdds(log_odds_[slot])) applyInflation(v, -1);
    log_odds_[slot] = log_min_;
    known_[slot] = 1;
  }
  return inside;
}

std::vector<Eigen::Vector3i> LocalOccupancyGrid::voxels(VoxelState state) const {
  std::vector<Eigen::Vector3i> out;
  for (std::size_t s = 0; s < log_odds_.size(); ++s) {
    const VoxelState here =
        !known_[s] ? VoxelState::kUnknown
                   : (occupiedLogOdds(log_odds_[s]) ? VoxelState::kOccupied : VoxelState::kFree);
    if (here == state) out.push_back(ring_.globalOf(s));
  }
  return out;
}

bool LocalOccupancyGrid::virtualSolid(int z_index) const {
  const double zc = (z_index + 0.5) * config_.resolution;
  return (config_.virtual_floor && zc < *config_.virtual_floor) ||
         (config_.virtual_ceiling && zc > *config_.virtual_ceiling);
}

VoxelState LocalOccupancyGrid::state(const Eigen::Vector3i& voxel) const {
  if (!ring_.inWindow(voxel)) return VoxelState::kUnknown;
  const std::size_t slot = ring_.linearSlot(voxel);
  if (!known_[slot]) return VoxelState::kUnknown;
  return occupiedLogOdds(log_odds_[slot]) ? VoxelState::kOccupied : VoxelState::kFree;
}

bool LocalOccupancyGrid::occupied(const Eigen::Vector3i& voxel) const {
  if (!ring_.inWindow(voxel)) return false;
  return virtualSolid(voxel.z()) || occupiedLogOdds(log_odds_[ring_.linearSlot(voxel)]);
}

bool LocalOccupancyGrid::inflated(const Eigen::Vector3i& voxel) const {
  if (!ring_.inWindow(voxel)) return false;
  const double zc = (voxel.z() + 0.5) * config_.resolution, r = config_.inflation_radius;
  if ((config_.virtual_floor && zc < *config_.virtual_floor + r) ||
      (config_.virtual_ceiling && zc > *config_.virtual_ceiling - r)) {
    return true;
  }
  return inflation_count_[ring_.linearSlot(voxel)] > 0;
}

float LocalOccupancyGrid::logOdds(const Eigen::Vector3i& voxel) const {
  return ring_.inWindow(voxel) ? log_odds_[ring_.linearSlot(voxel)] : 0.0f;
}

void LocalOccupancyGrid::extractOccupancy(BinaryOccupancy& out, int solid_layers) const {
  const VoxelBox& w = ring_.window();
  const double r = config_.resolution;
  int z0 = w.min_index.z(), z1 = w.min_index.z() + w.size.z();  // layers [z0, z1)
  out.solid_below.reset();
  out.solid_above.reset();
  if (solid_layers >= 1) {
    int free0 = z0, free1 = z1;  // the layers that are not virtual solid: [free0, free1)
    while (free0 < z1 && virtualSolid(free0)) ++free0;
    while (free1 > free0 && virtualSolid(free1 - 1)) --free1;
    if (free0 < free1) {  // (a window wholly inside the floor or the ceiling stays whole)
      if (free0 > z0 && config_.virtual_floor) {
        z0 = std::max(z0, free0 - solid_layers);
        out.solid_below = (free0 - 1 + 0.5) * r;
      }
      if (free1 < z1 && config_.virtual_ceiling) {
        z1 = std::min(z1, free1 + solid_layers);
        out.solid_above = (free1 + 0.5) * r;
      }
    }
  }
  out.box = w;
  out.box.min_index.z() = z0;
  out.box.size.z() = z1 - z0;
  out.occupied.resize(out.box.count());
  std::vector<std::size_t> sx(static_cast<std::size_t>(w.size.x())),
      sy(static_cast<std::size_t>(w.size.y()));
  for (int x = 0; x < w.size.x(); ++x)
    sx[static_cast<std::size_t>(x)] = static_cast<std::size_t>(ring_.slot(w.min_index.x() + x, 0));
  for (int y = 0; y < w.size.y(); ++y)
    sy[static_cast<std::size_t>(y)] = static_cast<std::size_t>(ring_.slot(w.min_index.y() + y, 1));
  const auto nx = static_cast<std::size_t>(w.size.x()), ny = static_cast<std::size_t>(w.size.y());
  std::size_t i = 0;
  for (int z = z0; z < z1; ++z) {
    const std::size_t zbase = static_cast<std::size_t>(ring_.slot(z, 2)) * ny;
    const bool solid = virtualSolid(z);
    for (int y = 0; y < w.size.y(); ++y) {
      const std::size_t row = nx * (sy[static_cast<std::size_t>(y)] + zbase);
      for (int x = 0; x < w.size.x(); ++x, ++i) {
        out.occupied[i] =
            (solid || occupiedLogOdds(log_odds_[row + sx[static_cast<std::size_t>(x)]])) ? 1 : 0;
      }
    }
  }
}

std::vector<Eigen::Vector3f> LocalOccupancyGrid::occupiedVoxelCenters() const {
  std::vector<Eigen::Vector3f> out;
  for (std::size_t s = 0; s < log_odds_.size(); ++s) {
    if (occupiedLogOdds(log_odds_[s]))
      out.push_back(voxelCenter(ring_.globalOf(s), config_.resolution).cast<float>());
  }
  return out;
}

}  // namespace gpa::map
