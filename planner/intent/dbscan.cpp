#include "planner/intent/dbscan.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

namespace gpa::intent {
namespace {

// The 124 cell offsets within two cells on every axis: the 62 forward ones (later in x-fastest
// order: each pair of cells met once), the 13 adjacent first, then their 62 opposites.
constexpr int kForwardAdjacent = 13, kForward = 62, kAll = 124;
constexpr std::array<std::array<int, 3>, kAll> kOffsets = [] {
  std::array<std::array<int, 3>, kAll> out{};
  int k = 0;
  for (const int reach : {1, 2})
    for (int dz = -2; dz <= 2; ++dz)
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int m = std::max({dx < 0 ? -dx : dx, dy < 0 ? -dy : dy, dz < 0 ? -dz : dz});
          const bool forward = dz > 0 || (dz == 0 && (dy > 0 || (dy == 0 && dx > 0)));
          if (m == reach && forward) out[static_cast<std::size_t>(k++)] = {dx, dy, dz};
        }
  for (int i = 0; i < kForward; ++i) {
    const auto& o = out[static_cast<std::size_t>(i)];
    out[static_cast<std::size_t>(kForward + i)] = {-o[0], -o[1], -o[2]};
  }
  return out;
}();

constexpr std::int64_t kMaxCells = std::int64_t{1} << 26;

// A counting sort: the entries k < n with group(k) >= 0 (of `groups`), in order of k within each
// group, as offsets `start` (groups + 1) into `items` (value(k) each); `fill` is scratch.
template <class Group, class Value>
void bucket(std::size_t n, int groups, Group group, Value value, std::vector<int>& start,
            std::vector<int>& items, std::vector<int>& fill) {
  start.assign(static_cast<std::size_t>(groups) + 1, 0);
  for (std::size_t k = 0; k < n; ++k)
    if (const int g = group(k); g >= 0) ++start[static_cast<std::size_t>(g) + 1];
  for (int g = 0; g < groups; ++g)
    start[static_cast<std::size_t>(g) + 1] += start[static_cast<std::size_t>(g)];
  items.resize(static_cast<std::size_t>(start.back()));
  fill.assign(start.begin(), start.end() - 1);
  for (std::size_t k = 0; k < n; ++k)
    if (const int g = group(k); g >= 0)
      items[static_cast<std::size_t>(fill[static_cast<std::size_t>(g)]++)] = value(k);
}

}  // namespace

int Dbscan::find(int cell) {
  auto& p = parent_;
  while (p[static_cast<std::size_t>(cell)] != cell) {
    const auto c = static_cast<std::size_t>(cell);
    p[c] = p[static_cast<std::size_t>(p[c])];  // path halving
    cell = p[c];
  }
  return cell;
}

void Dbscan::run(const float* x, const float* y, const float* z, int n, double eps,
                 int min_points) {
  if (!(std::isfinite(eps) && eps > 0.0))
    throw std::invalid_argument("dbscan: eps must be positive");
  if (min_points < 1) throw std::invalid_argument("dbscan: min_points must be at least 1");
  if (n < 0) throw std::invalid_argument("dbscan: negative point count");
  for (const std::int64_t s : slot_of_cell_) cell_of_slot_[static_cast<std::size_t>(s)] = -1;
  slot_of_cell_.clear();
  const auto N = static_cast<std::size_t>(n);
  label_.assign(N, -1);
  core_start_.assign(1, 0);
  core_points_.clear();
  border_start_.assign(1, 0);
  border_points_.clear();
  if (n == 0) return;

  double lo[3] = {x[0], y[0], z[0]}, hi[3] = {x[0], y[0], z[0]};
  for (std::size_t i = 0; i < N; ++i) {
    const double p[3] = {x[i], y[i], z[i]};
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(p[a]))
        throw std::invalid_argument("dbscan: point " + std::to_string(i) + " is not finite");
      lo[a] = std::min(lo[a], p[a]);
      hi[a] = std::max(hi[a], p[a]);
    }
  }
  // A hair under eps / sqrt 3, so that rounding in the cell index never puts two points more than
  // eps apart into one cell; points within eps still lie at most two cells apart.
  const double side = eps / std::sqrt(3.0) * (1.0 - 1e-12);
  std::int64_t dim[3];
  for (int a = 0; a < 3; ++a) {
    const double cells = std::floor((hi[a] - lo[a]) / side) + 1.0;
    if (cells > static_cast<double>(kMaxCells))
      throw std::invalid_argument("dbscan: eps " + std::to_string(eps) +
                                  " is too small for points spread over " +
                                  std::to_string(hi[a] - lo[a]));
    dim[a] = static_cast<std::int64_t>(cells);
  }
  const std::int64_t total = dim[0] * dim[1] * dim[2];
  if (total > kMaxCells)
    throw std::invalid_argument("dbscan: eps " + std::to_string(eps) +
                                " is too small for the points' extent (" + std::to_string(total) +
                                " cells)");
  if (cell_of_slot_.size() < static_cast<std::size_t>(total))
    cell_of_slot_.resize(static_cast<std::size_t>(total), -1);

  // 1. The cells in slot order (so that the neighbour lookups below sweep memory) and their
  // points (ascending indices within a cell).
  const double inv_side = 1.0 / side;
  point_cell_.resize(N);  // (the point's slot first)
  for (std::size_t i = 0; i < N; ++i) {
    const double p[3] = {x[i], y[i], z[i]};
    std::int64_t c[3];
    for (int a = 0; a < 3; ++a)
      c[a] = std::min(dim[a] - 1, static_cast<std::int64_t>((p[a] - lo[a]) * inv_side));
    const std::int64_t slot = (c[2] * dim[1] + c[1]) * dim[0] + c[0];
    point_cell_[i] = static_cast<int>(slot);
    std::int32_t& mark = cell_of_slot_[static_cast<std::size_t>(slot)];
    if (mark < 0) {
      mark = 0;
      slot_of_cell_.push_back(slot);
    }
  }
  if (total <= 32 * static_cast<std::int64_t>(N)) {  // a sweep of the slots is the cheaper sort
    slot_of_cell_.clear();
    for (std::int64_t slot = 0; slot < total; ++slot)
      if (cell_of_slot_[static_cast<std::size_t>(slot)] >= 0) slot_of_cell_.push_back(slot);
  } else {
    std::sort(slot_of_cell_.begin(), slot_of_cell_.end());
  }
  cell_coord_.resize(3 * slot_of_cell_.size());
  for (std::size_t c = 0; c < slot_of_cell_.size(); ++c) {
    const std::int64_t slot = slot_of_cell_[c];
    cell_of_slot_[static_cast<std::size_t>(slot)] = static_cast<std::int32_t>(c);
    cell_coord_[3 * c] = static_cast<std::int32_t>(slot % dim[0]);
    cell_coord_[3 * c + 1] = static_cast<std::int32_t>(slot / dim[0] % dim[1]);
    cell_coord_[3 * c + 2] = static_cast<std::int32_t>(slot / (dim[0] * dim[1]));
  }
  for (std::size_t i = 0; i < N; ++i)
    point_cell_[i] = cell_of_slot_[static_cast<std::size_t>(point_cell_[i])];
  const std::size_t cells = slot_of_cell_.size();
  auto index = [](std::size_t k) { return static_cast<int>(k); };
  bucket(
      N, static_cast<int>(cells), [&](std::size_t i) { return point_cell_[i]; }, index, cell_start_,
      cell_items_, fill_);
  // The cells of the 124 neighbour slots of cell c that hold points, through `visit(d)`.
  // (Offsets [first, last) of kOffsets only, when given.)
  std::int64_t slot_step[kAll];  // kOffsets in slots
  for (int k = 0; k < kAll; ++k) {
    const auto& o = kOffsets[static_cast<std::size_t>(k)];
    slot_step[k] = (o[2] * dim[1] + o[1]) * dim[0] + o[0];
  }
  auto neighbours = [&](std::size_t c, auto&& visit, int first = 0, int last = kAll) {
    const std::int64_t slot = slot_of_cell_[c];
    const std::int32_t* cc = cell_coord_.data() + 3 * c;
    for (int k = first; k < last; ++k) {
      const auto& o = kOffsets[static_cast<std::size_t>(k)];
      const std::int64_t nx = cc[0] + o[0], ny = cc[1] + o[1], nz = cc[2] + o[2];
      if (nx < 0 || ny < 0 || nz < 0 || nx >= dim[0] || ny >= dim[1] || nz >= dim[2]) continue;
      const std::int32_t d = cell_of_slot_[static_cast<std::size_t>(slot + slot_step[k])];
      if (d >= 0 && visit(static_cast<std::size_t>(d))) return true;
    }
    return false;
  };
  // All 124, the adjacent ones first.
  auto nearestFirst = [&](std::size_t c, auto&& visit) {
    for (const auto& [first, last] :
         {std::pair{0, kForwardAdjacent}, std::pair{kForward, kForward + kForwardAdjacent},
          std::pair{kForwardAdjacent, kForward}, std::pair{kForward + kForwardAdjacent, kAll}}) {
      if (neighbours(c, visit, first, last)) return;
    }
  };
  // The squared distance between two boxes (min x, y, z, max x, y, z).
  auto boxGap2 = [](const float* a, const float* b) {
    double sum = 0.0;
    for (int k = 0; k < 3; ++k) {
      const double g = std::max(
          {0.0, static_cast<double>(b[k]) - a[3 + k], static_cast<double>(a[k]) - b[3 + k]});
      sum += g * g;
    }
    return sum;
  };
  // The squared distance from point i to a cell's box (min x, y, z, max x, y, z).
  auto pointGap2 = [&](const float* b, int i) {
    const double p[3] = {x[i], y[i], z[i]};
    double sum = 0.0;
    for (int a = 0; a < 3; ++a) {
      const double g = std::max({0.0, b[a] - p[a], p[a] - b[3 + a]});
      sum += g * g;
    }
    return sum;
  };
  const double eps2 = eps * eps;
  auto within = [&](int i, int j) {
    const double dx = static_cast<double>(x[i]) - x[j], dy = static_cast<double>(y[i]) - y[j],
                 dz = static_cast<double>(z[i]) - z[j];
    return dx * dx + dy * dy + dz * dz <= eps2;
  };
  auto items = [&](std::size_t c) {
    return std::span<const int>(cell_items_.data() + cell_start_[c],
                                static_cast<std::size_t>(cell_start_[c + 1] - cell_start_[c]));
  };

  // 2. The core points (label 0 for now): a full cell makes all its points core; elsewhere the
  // points within eps are counted up to min_points.
  for (std::size_t c = 0; c < cells; ++c) {
    const std::span<const int> own = items(c);
    if (static_cast<int>(own.size()) >= min_points) {
      for (const int i : own) label_[static_cast<std::size_t>(i)] = 0;
      continue;
    }
    for (const int i : own) {
      int count = static_cast<int>(own.size());
      nearestFirst(c, [&](std::size_t d) {
        for (const int j : items(d)) {
          if (within(i, j) && ++count >= min_points) return true;
        }
        return false;
      });
      if (count >= min_points) label_[static_cast<std::size_t>(i)] = 0;
    }
  }

  // 3. The components of the core cells: union-find, each cell pair tested once and only while
  // the two are apart (the bounding boxes of their core points first); the adjacent cells first,
  // which join a surface's cells, so that the pairs two cells apart are seldom tested.
  parent_.resize(cells);
  box_.assign(cells * 6, 0.0f);
  std::vector<int>& first_core = cell_label_;  // a cell's first core point, or -1
  first_core.assign(cells, -1);
  for (std::size_t c = 0; c < cells; ++c) {
    parent_[c] = static_cast<int>(c);
    float* b = box_.data() + 6 * c;
    for (const int i : items(c)) {
      if (label_[static_cast<std::size_t>(i)] < 0) continue;
      const float p[3] = {x[i], y[i], z[i]};
      if (first_core[c] < 0) {
        first_core[c] = i;
        for (int a = 0; a < 3; ++a) b[a] = b[3 + a] = p[a];
      }
      for (int a = 0; a < 3; ++a) b[a] = std::min(b[a], p[a]), b[3 + a] = std::max(b[3 + a], p[a]);
    }
  }
  auto join = [&](std::size_t c, std::size_t d) {
    if (first_core[d] < 0) return false;
    const int rc = find(static_cast<int>(c)), rd = find(static_cast<int>(d));
    if (rc == rd) return false;
    const float* b = box_.data() + 6 * d;
    if (boxGap2(box_.data() + 6 * c, b) > eps2) return false;
    for (const int i : items(c)) {
      if (label_[static_cast<std::size_t>(i)] < 0 || pointGap2(b, i) > eps2) continue;
      for (const int j : items(d)) {
        if (label_[static_cast<std::size_t>(j)] >= 0 && within(i, j)) {
          parent_[static_cast<std::size_t>(rd)] = rc;
          return false;
        }
      }
    }
    return false;
  };
  for (std::size_t c = 0; c < cells; ++c) {
    if (first_core[c] >= 0)
      neighbours(
          c, [&](std::size_t d) { return join(c, d); }, 0, kForwardAdjacent);
  }
  // The cells two apart: only where another component of the adjacent joins comes within eps of
  // the cell's core points (their bounding boxes tell), when there are few such components.
  std::vector<int>& component = cell_component_;  // a core cell's component of the adjacent joins
  std::vector<float> component_box;
  std::vector<int> component_root;
  for (std::size_t c = 0; c < cells; ++c) {
    if (first_core[c] < 0 || find(static_cast<int>(c)) != static_cast<int>(c)) continue;
    component_root.push_back(static_cast<int>(c));
  }
  const bool few = component_root.size() <= 64;
  if (few) {
    component_box.assign(component_root.size() * 6, 0.0f);
    std::vector<int> slot_of_root(cells, -1);
    for (std::size_t k = 0; k < component_root.size(); ++k)
      slot_of_root[static_cast<std::size_t>(component_root[k])] = static_cast<int>(k);
    std::vector<bool> seen(component_root.size(), false);
    for (std::size_t c = 0; c < cells; ++c) {
      if (first_core[c] < 0) continue;
      const auto k = static_cast<std::size_t>(
          slot_of_root[static_cast<std::size_t>(find(static_cast<int>(c)))]);
      float* cb = component_box.data() + 6 * k;
      const float* b = box_.data() + 6 * c;
      for (int a = 0; a < 3; ++a) {
        cb[a] = seen[k] ? std::min(cb[a], b[a]) : b[a];
        cb[3 + a] = seen[k] ? std::max(cb[3 + a], b[3 + a]) : b[3 + a];
      }
      seen[k] = true;
    }
    component.assign(cells, -1);
    for (std::size_t c = 0; c < cells; ++c)
      if (first_core[c] >= 0)
        component[c] = slot_of_root[static_cast<std::size_t>(find(static_cast<int>(c)))];
  }
  auto nearOtherComponent = [&](std::size_t c) {
    const float* a = box_.data() + 6 * c;
    for (std::size_t k = 0; k < component_root.size(); ++k) {
      if (static_cast<int>(k) == component[c]) continue;
      if (boxGap2(a, component_box.data() + 6 * k) <= eps2) return true;
    }
    return false;
  };
  for (std::size_t c = 0; c < cells; ++c) {
    if (first_core[c] < 0 || (few && !nearOtherComponent(c))) continue;
    neighbours(
        c, [&](std::size_t d) { return join(c, d); }, kForwardAdjacent, kForward);
  }

  // 4. Labels in the order of each cluster's lowest point index; the core points per cluster.
  std::vector<int>& root_label = cell_component_;  // (reused: per root cell, its label or -1)
  root_label.assign(cells, -1);
  int clusters = 0;
  for (std::size_t i = 0; i < N; ++i) {
    if (label_[i] < 0) continue;
    const auto root = static_cast<std::size_t>(find(point_cell_[i]));
    if (root_label[root] < 0) root_label[root] = clusters++;
    label_[i] = root_label[root];
  }
  bucket(
      N, clusters, [&](std::size_t i) { return label_[i]; }, index, core_start_, core_points_,
      fill_);

  // 5. The border points: every cluster with a core point within eps (the own cell's core points
  // all are), as (label, point) pairs, then per cluster. A cell's core points share one cluster,
  // so a cell is skipped once its cluster is found, or when its core points' box lies farther.
  border_pairs_.clear();
  std::vector<int> found;
  for (std::size_t c = 0; c < cells; ++c) {
    for (const int i : items(c)) {
      if (label_[static_cast<std::size_t>(i)] >= 0) continue;
      found.clear();
      if (first_core[c] >= 0) found.push_back(label_[static_cast<std::size_t>(first_core[c])]);
      neighbours(c, [&](std::size_t d) {
        if (first_core[d] < 0) return false;
        const int l = label_[static_cast<std::size_t>(first_core[d])];
        if (std::find(found.begin(), found.end(), l) != found.end()) return false;
        if (pointGap2(box_.data() + 6 * d, i) > eps2) return false;
        for (const int j : items(d)) {
          if (label_[static_cast<std::size_t>(j)] >= 0 && within(i, j)) {
            found.push_back(l);
            break;
          }
        }
        return false;
      });
      for (const int l : found) {
        border_pairs_.push_back(l);
        border_pairs_.push_back(i);
      }
    }
  }
  bucket(
      border_pairs_.size() / 2, clusters, [&](std::size_t k) { return border_pairs_[2 * k]; },
      [&](std::size_t k) { return border_pairs_[2 * k + 1]; }, border_start_, border_points_,
      fill_);
  for (int k = 0; k < clusters; ++k) {
    auto* b = border_points_.data() + border_start_[static_cast<std::size_t>(k)];
    std::sort(b, border_points_.data() + border_start_[static_cast<std::size_t>(k) + 1]);
  }
}

}  // namespace gpa::intent
