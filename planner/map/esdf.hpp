// The ESDF: an exact signed Euclidean distance transform of a binary occupancy box, computed
// separably with the Felzenszwalb-Huttenlocher lower envelope of parabolas (Theory of Computing
// 8, 2012), and queried with trilinear interpolation. It implements traj::DistanceField, so the
// optimiser's J_c and J_vis read it unchanged.
//
// Values at voxel centres (exact, in metres):
//   free voxel      d = distance from its centre to the nearest occupied voxel centre;
//   occupied voxel  d = resolution - distance from its centre to the nearest free voxel centre
//                   (so d = 0 on an occupied voxel next to free space, negative deeper inside;
//                   the field is then continuous with slope ~1 across a surface).
//   A box with no occupied voxel reports kFreeSpaceDistance everywhere; one with no free voxel
//   reports resolution - kFreeSpaceDistance everywhere.
// Queries:
//   inside the box: trilinear interpolation between voxel centres (clamped to the outermost
//   centres within half a voxel of a face) and its analytic gradient; in_domain = true.
//   outside the box: a lower bound on the distance to every obstacle the box holds (up to the
//   interpolation error at c), max(e, d(c) - e) with c the nearest point of the box and
//   e = |p - c|; in_domain = false. It is continuous at the faces wherever d(c) >= 0; where a
//   solid is cut by a face it jumps from d(c) < 0 inside to e outside (outside the box the
//   solid is unknown, and unknown counts as free). Never stale or uninitialised.
//   before the first compute() (or for an empty box): kFreeSpaceDistance, in_domain = false.
//   solid half-spaces (BinaryOccupancy::solid_below / solid_above, a virtual floor or ceiling cut
//   short): everywhere, the value is at most the signed distance to the half-space's plane, with
//   its gradient where that is lower. Inside the box this changes nothing (the kept solid layer
//   already gives the field those values at every centre, and trilinear interpolation is exact on
//   a linear function); outside it, below the floor is inside an obstacle, as it should be.
// The interpolated value is exact at voxel centres only: between them it can exceed the true
// distance to the nearest occupied centre by up to about a quarter voxel next to an isolated
// voxel (the optimiser's safety margin covers it).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "planner/map/voxel_box.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::map {

// Threads lent by the caller (the planner starts none: planner/README.md, Contracts): run(n, work)
// calls work(k) for every k in [0, n), in any order and possibly at once, and returns when all
// have returned. count <= 1 or no run: the caller's thread does everything.
struct Workers {
  int count = 1;
  std::function<void(int, const std::function<void(int)>&)> run;
};

class Esdf final : public traj::DistanceField {
 public:
  // Recomputes the whole field from `occupancy` (its box becomes the field's box). Buffers are
  // reused while the box size stays the same, so a steady refresh allocates nothing. With
  // `workers` the slabs and then the columns are split into workers.count shares run through
  // workers.run; every line's transform is exact, so the field is the same for any split.
  void compute(const BinaryOccupancy& occupancy, const Workers& workers = {});

  traj::DistanceSample evaluate(const Eigen::Vector3d& p, double t) const override;

  // The exact value at a voxel centre (global index; must lie in box()).
  float voxelDistance(const Eigen::Vector3i& global_index) const;
  const VoxelBox& box() const { return box_; }
  bool empty() const { return distance_.empty(); }

 private:
  VoxelBox box_;
  std::vector<float> distance_;                      // metres, x fastest (VoxelBox::linear)
  std::optional<double> solid_below_, solid_above_;  // from the occupancy (see above)
  // for evaluate(): the box's faces, 1 / resolution, the last centre and cell per axis, and the
  // step to the next voxel per axis (0 on an axis one voxel thick)
  Eigen::Vector3d lower_ = Eigen::Vector3d::Zero(), upper_ = Eigen::Vector3d::Zero();
  double inv_resolution_ = 10.0;
  Eigen::Array3d last_centre_ = Eigen::Array3d::Zero();
  Eigen::Array3i last_cell_ = Eigen::Array3i::Zero();
  std::ptrdiff_t step_[3] = {0, 0, 0};
  // Scratch, sized per box (esdf.cpp): squared distances in voxel units, exact integers, to the
  // nearest occupied (pos) and free (neg) voxel; per thread, one line's lower envelope of
  // parabolas and one line's padded copy and best values for the search.
  struct Parabola {
    std::int32_t v, h, num, den;  // site, f(site) + site^2, left boundary num / den (den > 0)
  };
  struct Backoff {
    int wait = 0, next = 8;  // lines left to send straight to the envelope, the next such wait
  };
  struct LineScratch {
    std::vector<Parabola> envelope;
    std::vector<std::int32_t> padded, best;
    Backoff backoff[4];  // per pass (x, z) and sign (pos, neg)
  };
  std::vector<std::int32_t> squared_pos_, squared_neg_;
  std::vector<LineScratch> scratch_;

  static void envelopeLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s);
  static bool searchLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s);
  static void transformLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s,
                            Backoff& backoff);
  void slabPasses(const std::uint8_t* occupied, int z, LineScratch& s);
  void finish(const std::uint8_t* occupied, std::ptrdiff_t begin, std::ptrdiff_t n);
  void interpolate(const Eigen::Vector3d& c, double& value, Eigen::Vector3d& gradient) const;
  traj::DistanceSample evaluateBox(const Eigen::Vector3d& p) const;  // without the half-spaces
};

// The centre of the voxel nearest to p (Euclidean distance from p) whose exact value
// (Esdf::voxelDistance) is at least `clearance`, within `radius` of p and inside the field's box;
// none when there is no such voxel. Every voxel of the cube about p is tried; ties go to the
// lowest index (z, then y, then x).
std::optional<Eigen::Vector3d> nearestVoxelWithClearance(const Esdf& field,
                                                         const Eigen::Vector3d& p, double clearance,
                                                         double radius);

}  // namespace gpa::map
