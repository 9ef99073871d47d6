// The simulator's ground truth: a world of analytic primitives (the floor, vertical cylinders,
// yawed boxes, rings as tori, rectangular gates) and the queries the rest of the simulator needs:
// the exact signed distance with its gradient (collisions, clearance, metrics), the first hit of a
// ray (depth and FPV rendering, "first fully in view" of surprise obstacles) and the pass test of a
// course element (ring and gate passes). World coordinates: z up, floor at z = 0
// (planner/README.md, Conventions). The world implements traj::DistanceField so ground truth can
// stand in wherever the planner's interface is expected, in tests and metrics only: the planner
// itself never sees it (hardware/README.md, The link).
//
// Speed: each primitive is compiled once, when added, into the numbers its queries use (sines and
// cosines, half extents, torus radii, the gate's bars, a bounding sphere and box). Rays walk a
// uniform grid over the world's xy bounds (Amanatides-Woo) and test only the primitives of the
// cells they cross, each after a box reject; distance queries visit rings of cells nearest first
// and stop when the ring's distance exceeds the best so far. Queries allocate nothing and are
// safe to call from several threads at once (const, no caches). A frame's primary rays share
// one origin, so ViewRays (below) replaces the 3-D walk for them: per frame, each primitive's box
// is projected into the image and listed in the 8 x 8 pixel tiles it covers, sorted by its near
// bound (the distance to its box); a ray tests its tile's list in that order and stops at the
// first entry beyond its hit, the floor seen from above as a plane and cylinders from outside as
// the side's near root on per-frame origin terms (about 4x fewer ns per ray than the walk on
// the 750-pillar forest of tests/bench/bench_render.cpp, BM_RayCast).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::sim {

struct Aabb {
  Eigen::Vector3d min = Eigen::Vector3d::Zero();
  Eigen::Vector3d max = Eigen::Vector3d::Zero();
};

// The floor: the slab [min, max] (xy) x [-thickness, 0], i.e. the z = 0 plane within the world's
// bounds, solid below so that points under it have a negative distance.
struct Floor {
  Eigen::Vector2d min = Eigen::Vector2d::Zero();
  Eigen::Vector2d max = Eigen::Vector2d::Zero();
  double thickness = 0.5;  // m, depth of the solid slab below z = 0
};

// Vertical cylinder (axis along world z) with flat caps at z_min and z_max.
struct Cylinder {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.0;
  double z_min = 0.0;
  double z_max = 0.0;
};

// Box of full edge lengths `size` about `center`, turned by `yaw` (rad) about world z.
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double yaw = 0.0;
};

// Ring: a torus about `center` whose axis is the unit `normal` (the forward direction of a pass).
// The opening (hole) has radius inner_radius; the tube has diameter thickness, so the torus has
// major radius inner_radius + thickness / 2 and minor radius thickness / 2.
struct Ring {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();
  double inner_radius = 0.0;
  double thickness = 0.0;
};

// The unit axis of yaw (about world z from +x) and pitch (elevation of the axis, positive up),
// both in radians: (cos p cos y, cos p sin y, sin p).
Eigen::Vector3d axisFromYawPitch(double yaw, double pitch);

// Gate: a rectangular frame. In its local frame (x = forward normal = world x turned by yaw, y to
// the left, z up) the opening is |y| <= inner_width / 2, |z| <= inner_height / 2 about `center`;
// bars of square-ish section bar_thickness (in the frame's plane) x bar_depth (along x) surround
// it. With posts, two bars under the side bars reach the floor (z = 0).
struct Gate {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // centre of the opening
  double yaw = 0.0;
  double inner_width = 0.0;
  double inner_height = 0.0;
  double bar_thickness = 0.1;
  double bar_depth = 0.1;
  bool posts = false;
};

using Shape = std::variant<Floor, Cylinder, Box, Ring, Gate>;
enum class PrimitiveKind : std::uint8_t { kFloor, kCylinder, kBox, kRing, kGate };  // = index
const char* kindName(PrimitiveKind kind);  // "floor", "cylinder", "box", "ring", "gate"

struct Primitive {
  std::string id;
  Shape shape;
  Eigen::Vector3f color = Eigen::Vector3f(0.6f, 0.6f, 0.6f);  // linear RGB in [0, 1]
  bool surprise = false;  // a surprise obstacle (hidden until close, Sec. VI-D of the paper)

  PrimitiveKind kind() const { return static_cast<PrimitiveKind>(shape.index()); }
  bool isCourseElement() const {
    return kind() == PrimitiveKind::kRing || kind() == PrimitiveKind::kGate;
  }
};

struct WorldDistance {
  double distance = traj::kFreeSpaceDistance;          // signed, m (negative inside)
  Eigen::Vector3d gradient = Eigen::Vector3d::Zero();  // unit, d distance / d p
  int primitive = -1;                                  // nearest primitive, -1: none
};

struct RayHit {
  bool hit = false;
  double range = 0.0;  // m along the unit direction
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();  // outward unit surface normal at point
  int primitive = -1;
};

// A segment's crossing of a course element's plane (a ring's mid-plane, a gate's bar mid-plane).
struct Pass {
  bool through = false;    // crossed inside the opening by at least the margin
  int direction = 0;       // +1 along the forward normal, -1 against it, 0 no plane crossing
  double clearance = 0.0;  // at the crossing: how far inside the opening edge (m, < 0 outside)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // the crossing point (when direction != 0)
};

struct WorldConfig {
  double grid_cell = 2.0;            // m, edge of the xy cells rays and distance queries visit
  int max_cells_per_primitive = 64;  // primitives covering more cells are tested by every ray
};

class World final : public traj::DistanceField {
 public:
  explicit World(const Aabb& bounds = {}, const WorldConfig& config = {});

  // Validates the primitive (finite numbers, positive sizes, unique non-empty id, unit-length
  // normal after normalisation) and returns its index; throws std::invalid_argument naming the
  // problem.
  int add(Primitive primitive);
  // Adds the floor (kind kFloor, id "floor") over the bounds' xy.
  int addFloor(const Eigen::Vector3f& color = Eigen::Vector3f(0.45f, 0.45f, 0.42f));

  const Aabb& bounds() const { return bounds_; }
  const WorldConfig& config() const { return config_; }
  int size() const { return static_cast<int>(primitives_.size()); }
  const std::vector<Primitive>& primitives() const { return primitives_; }
  const Primitive& primitive(int i) const { return primitives_.at(static_cast<std::size_t>(i)); }
  int find(std::string_view id) const;  // index of the primitive with this id, -1 if none
  Aabb primitiveBounds(int i) const;    // tight axis-aligned box of primitive i

  // Exact signed distance of the union (the minimum over the primitives; exact outside every
  // primitive, and inside one that overlaps no other) with its gradient and the nearest
  // primitive. Empty world: traj::kFreeSpaceDistance, zero gradient, primitive -1.
  WorldDistance signedDistance(const Eigen::Vector3d& p) const;
  // The same for primitive i alone (exact; a gate's posts join its frame by the minimum).
  WorldDistance primitiveDistance(int i, const Eigen::Vector3d& p) const;

  // The first surface along origin + t * dir, 0 <= t <= max_range (dir need not be unit; ranges
  // are metres along it). An origin inside a primitive hits it at range 0. Analytic for the
  // floor, cylinders, boxes and gates; the torus as the quartic's first root, isolated through
  // its derivatives' roots and refined by bisection.
  RayHit raycast(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range) const;
  RayHit primitiveRaycast(int i, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                          double max_range) const;

  // Does the segment a -> b pass through course element i (a ring or a gate; anything else
  // throws std::invalid_argument)? Crossing the plane counts from the side s(a) < 0 to s(b) >= 0
  // as forward (and s(a) >= 0 to s(b) < 0 as backward), so consecutive segments count a crossing
  // once; `through` needs the crossing point at least `margin` inside the opening.
  Pass passes(int i, const Eigen::Vector3d& a, const Eigen::Vector3d& b, double margin = 0.0) const;
  // A ring's normal or a gate's local x: the direction of a forward pass.
  Eigen::Vector3d forwardNormal(int i) const;

  // traj::DistanceField: the ground truth as the planner's interface (tests and metrics only).
  traj::DistanceSample evaluate(const Eigen::Vector3d& p, double t) const override;

  // Compiled per-primitive data (implementation detail, public only for the .cpp's helpers).
  struct Compiled {
    PrimitiveKind kind = PrimitiveKind::kBox;
    Eigen::Vector3d center = Eigen::Vector3d::Zero();  // local frame origin
    double c = 1.0, s = 0.0;                           // yaw cosine and sine (box, gate)
    Eigen::Vector3d half = Eigen::Vector3d::Zero();    // box half extents (floor, box)
    Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // torus axis
    double major = 0.0, minor = 0.0;                   // torus radii; cylinder radius = major
    double z_lo = 0.0, z_hi = 0.0;                     // cylinder caps
    // Gate in its local frame: opening half width/height, outer half width/height, half depth.
    double wi = 0.0, hi = 0.0, wo = 0.0, ho = 0.0, hd = 0.0;
    int bars = 0;               // 4 frame bars (+ 2 posts)
    std::array<Aabb, 6> bar{};  // local boxes of the bars
    Eigen::Vector3d sphere_center = Eigen::Vector3d::Zero();
    double sphere_radius = 0.0;
    Aabb box;  // world-frame bounds
  };

 private:
  friend class ViewRays;
  void insertIntoGrid(int index);

  Aabb bounds_;
  WorldConfig config_;
  std::vector<Primitive> primitives_;
  std::vector<Compiled> compiled_;
  std::vector<Aabb> boxes_;  // compiled_[i].box, packed for the rays' rejects
  // Ray grid over the bounds' xy: per cell the indices of the primitives whose box overlaps it.
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;
  std::vector<int> global_;         // primitives tested by every ray (large or outside the grid)
  double z_lo_ = 0.0, z_hi_ = 0.0;  // z range of the grid's primitives (rays clip to it)
};

// The rays of one pinhole image: one origin, directions through the pixels (a rendered frame).
// Built once per frame; raycast(dir, r) then gives World::raycast(origin, dir, r)'s hit (to
// rounding; ties between primitives at one range may name another of them) in a fraction of its
// time: each primitive's box is projected into the image and listed, nearest first, in the 8 x 8
// pixel tiles it covers, so a ray tests only its tile's list and stops at the first entry whose
// near bound lies beyond its hit. Directions outside the image and ranges beyond the build's
// max_range go to World::raycast. The world must outlive the view and not change meanwhile;
// queries are const and thread-safe. build() again reuses the storage (a renderer keeps one view
// per thread: no allocations per frame).
class ViewRays {
 public:
  ViewRays() = default;  // empty: build() before raycast()
  ViewRays(const World& world, const Eigen::Vector3d& origin,
           const Eigen::Matrix3d& world_from_camera, const geometry::PinholeIntrinsics& k,
           double max_range) {
    build(world, origin, world_from_camera, k, max_range);
  }
  void build(const World& world, const Eigen::Vector3d& origin,
             const Eigen::Matrix3d& world_from_camera, const geometry::PinholeIntrinsics& k,
             double max_range);

  RayHit raycast(const Eigen::Vector3d& dir, double max_range) const;

 private:
  static constexpr int kTile = 8;  // px edge of a tile
  // How a primitive is tested: a box reject then World's exact hit; the floor seen from above
  // its top within its xy (the plane); a cylinder seen from outside its circle between its caps
  // (the side's near root, on origin terms the view precomputes).
  enum class Mode : std::int32_t { kGeneric, kFloorAbove, kCylinderSide };
  struct Probe {
    double ox = 0.0, oy = 0.0, cc = 0.0, inv_r = 0.0;  // origin - centre (xy), |.|^2 - r^2, 1 / r
    Mode mode = Mode::kGeneric;
  };
  struct Entry {
    float near;  // lower bound of the primitive's range from the origin (rounded down)
    std::int32_t index;
  };
  struct Span {  // a primitive's tile rectangle (build only)
    Entry entry;
    int x0, x1, y0, y1;
  };
  const World* world_ = nullptr;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d camera_from_world_ = Eigen::Matrix3d::Identity();
  geometry::PinholeIntrinsics k_;
  double max_range_ = -1.0;     // < 0: every query falls back
  int tx_ = 0, ty_ = 0;         // tiles across and down
  std::vector<int> start_;      // tile t's entries: [start_[t], start_[t + 1])
  std::vector<Entry> entries_;  // by near bound within a tile
  std::vector<Probe> probe_;    // per primitive
  std::vector<Span> spans_;     // scratch of build()
  std::vector<int> fill_;       // scratch of build()
};

}  // namespace gpa::sim
