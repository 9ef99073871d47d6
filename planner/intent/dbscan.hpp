// DBSCAN (Ester, Kriegel, Sander and Xu, KDD 1996) on 3-D points with the Euclidean eps-ball,
// exact: a point is core when at least min_points points (itself included) lie within eps of it;
// the clusters are the components of the core points joined by steps of at most eps, each with the
// non-core ("border") points that lie within eps of one of its core points; the rest is noise.
//
// The grid method (Gunawan 2013; de Berg, Gunawan and Roeloffzen 2017): cells of side eps / sqrt 3,
// so any two points of one cell lie within eps. A cell holding min_points points makes them all
// core, and a cell's core points are one component; points within eps of each other lie at most
// two cells apart on every axis (124 neighbour cells). The core cells are joined by union-find,
// their core points tested pairwise (after a bounding-box test) only when the two are not joined
// yet, so on a surface sampled much finer than eps the work grows with the cells, not with the
// points in an eps-ball. Written here because no packaged C++ library offers exact DBSCAN.
//
// A border point within eps of several clusters is listed by each (DBSCAN gives it to the first
// cluster that reaches it, so the order is the caller's: Algorithm 1's search order).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace gpa::intent {

class Dbscan {
 public:
  // Clusters the points (x[i], y[i], z[i]) for i < n, all finite. Buffers are kept between runs.
  // Throws std::invalid_argument for eps <= 0, min_points < 1, a non-finite point, or points
  // spread over more than 2^26 cells of side eps / sqrt 3 (eps too small for their extent).
  void run(const float* x, const float* y, const float* z, int n, double eps, int min_points);

  int clusterCount() const { return static_cast<int>(core_start_.size()) - 1; }
  bool core(int i) const { return label_[static_cast<std::size_t>(i)] >= 0; }
  // A core point's cluster (0 .. clusterCount() - 1); -1 for the other points.
  int label(int i) const { return label_[static_cast<std::size_t>(i)]; }
  // Cluster k's core points, and the border points within eps of one of them (ascending indices).
  std::span<const int> corePoints(int k) const { return slice(core_start_, core_points_, k); }
  std::span<const int> borderPoints(int k) const { return slice(border_start_, border_points_, k); }

 private:
  static std::span<const int> slice(const std::vector<int>& start, const std::vector<int>& items,
                                    int k) {
    const auto a = static_cast<std::size_t>(start[static_cast<std::size_t>(k)]);
    const auto b = static_cast<std::size_t>(start[static_cast<std::size_t>(k) + 1]);
    return {items.data() + a, b - a};
  }
  int find(int cell);

  std::vector<int> label_;
  std::vector<int> core_start_{0}, core_points_, border_start_{0}, border_points_;
  // The cells: a dense index over the points' bounding box (-1: empty), reset after each run.
  std::vector<std::int32_t> cell_of_slot_;
  std::vector<std::int64_t> slot_of_cell_;
  std::vector<std::int32_t> cell_coord_;  // per cell: its x, y, z index
  std::vector<int> cell_start_, cell_items_, point_cell_, parent_;
  std::vector<float> box_;  // per cell: the bounding box of its core points (6 floats)
  std::vector<int> cell_label_, cell_component_, border_pairs_, fill_;
};

}  // namespace gpa::intent
