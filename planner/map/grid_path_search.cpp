#include "planner/map/grid_path_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

namespace gpa::map {

const char* toString(GridPathStatus s) {
  switch (s) {
    case GridPathStatus::kFound:
      return "found";
    case GridPathStatus::kStartOutsideWindow:
      return "start_outside_window";
    case GridPathStatus::kGoalOutsideWindow:
      return "goal_outside_window";
    case GridPathStatus::kGoalBlocked:
      return "goal_blocked";
    case GridPathStatus::kNoPath:
      return "no_path";
    case GridPathStatus::kBudgetExceeded:
      return "budget_exceeded";
  }
  return "unknown";
}

// Samples a -> b at a quarter voxel.
bool segmentFree(const LocalOccupancyGrid& grid, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b) {
  const double step = 0.25 * grid.resolution();
  const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / step)));
  for (int i = 0; i <= n; ++i) {
    if (grid.inflated(Eigen::Vector3d(a + (b - a) * (static_cast<double>(i) / n)))) return false;
  }
  return true;
}

GridPathResult searchGridPath(const LocalOccupancyGrid& grid, const Eigen::Vector3d& start,
                              const Eigen::Vector3d& goal, const GridPathSearchConfig& config) {
  GridPathResult result;
  const VoxelBox& w = grid.window();
  const double res = grid.resolution();
  const Eigen::Vector3i s = voxelIndex(start, res), g = voxelIndex(goal, res);
  if (!w.contains(s)) return {GridPathStatus::kStartOutsideWindow, {}, 0};
  if (!w.contains(g)) return {GridPathStatus::kGoalOutsideWindow, {}, 0};
  if (grid.inflated(g)) return {GridPathStatus::kGoalBlocked, {}, 0};

  // Dense per-window bookkeeping, indexed by the box-local linear index, kept per thread between
  // searches: a voxel's entries are valid only when its stamp is this search's, so a search
  // touches only the voxels it visits (no clearing of the whole window, no fresh pages: zeroing
  // its 3.6 MB would take most of a search of a few hundred voxels).
  struct Workspace {
    std::vector<float> cost;
    std::vector<std::int32_t> parent;
    std::vector<std::uint32_t> stamp;  // 2 g: seen by search g; 2 g + 1: closed by it
    std::uint32_t generation = 0;
  };
  thread_local Workspace ws;
  const std::size_t count = w.count();
  if (ws.stamp.size() < count || ws.generation >= 0x7ffffff0u) {
    ws.cost.assign(count, 0.0f);
    ws.parent.assign(count, -1);
    ws.stamp.assign(count, 0u);
    ws.generation = 0;
  }
  const std::uint32_t seen = 2u * ++ws.generation, done = seen + 1u;
  struct CostView {
    Workspace& ws;
    std::uint32_t seen;
    float get(std::size_t i) const {
      return ws.stamp[i] >= seen ? ws.cost[i] : std::numeric_limits<float>::infinity();
    }
  };
  const CostView cost_of{ws, seen};
  auto closedAt = [&](std::size_t i) { return ws.stamp[i] == done; };
  auto setCost = [&](std::size_t i, float c, std::int32_t from) {
    ws.cost[i] = c;
    ws.parent[i] = from;
    ws.stamp[i] = seen;
  };
  std::vector<std::int32_t>& parent = ws.parent;
  auto local = [&](const Eigen::Vector3i& v) { return w.linear(v - w.min_index); };
  auto globalOf = [&](std::size_t i) -> Eigen::Vector3i {
    const auto nx = static_cast<std::size_t>(w.size.x()), ny = static_cast<std::size_t>(w.size.y());
    return Eigen::Vector3i(static_cast<int>(i % nx), static_cast<int>((i / nx) % ny),
                           static_cast<int>(i / (nx * ny))) +
           w.min_index;
  };
  auto heuristic = [&](const Eigen::Vector3i& v) {
    return static_cast<float>(config.heuristic_weight * (v - g).cast<double>().norm());
  };
  // A start inside the inflated zone may move only to voxels no deeper in it, until it is out.
  const bool start_inflated = grid.inflated(s);
  const float unknown_factor = static_cast<float>(config.unknown_cost_factor);
  using Entry = std::pair<float, std::size_t>;  // f, local index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  const std::size_t si = local(s), gi = local(g);
  setCost(si, 0.0f, -1);
  open.push({heuristic(s), si});
  static const float kStep[4] = {0.0f, 1.0f, std::sqrt(2.0f), std::sqrt(3.0f)};
  while (!open.empty()) {
    const auto [f, i] = open.top();
    open.pop();
    if (closedAt(i)) continue;
    const float cost_i = ws.cost[i];
    ws.stamp[i] = done;
    if (i == gi) break;
    if (++result.expansions > config.max_expansions)
      return {GridPathStatus::kBudgetExceeded, {}, result.expansions};
    const Eigen::Vector3i v = globalOf(i);
    const bool here_inflated = grid.inflated(v);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int k = std::abs(dx) + std::abs(dy) + std::abs(dz);
          if (k == 0) continue;
          const Eigen::Vector3i n = v + Eigen::Vector3i(dx, dy, dz);
          if (!w.contains(n)) continue;
          const std::size_t ni = local(n);
          if (closedAt(ni)) continue;
          if (grid.inflated(n) && !(start_inflated && here_inflated && !grid.occupied(n))) continue;
          const bool unknown = grid.state(n) == VoxelState::kUnknown;
          const float c = cost_i + kStep[k] * (unknown ? unknown_factor : 1.0f);
          if (c < cost_of.get(ni)) {
            setCost(ni, c, static_cast<std::int32_t>(i));
            open.push({c + heuristic(n), ni});
          }
        }
  }
  if (!closedAt(gi)) return {GridPathStatus::kNoPath, {}, result.expansions};

  std::vector<Eigen::Vector3d> raw;
  for (std::int64_t i = static_cast<std::int64_t>(gi); i >= 0;
       i = parent[static_cast<std::size_t>(i)]) {
    raw.push_back(voxelCenter(globalOf(static_cast<std::size_t>(i)), res));
    if (static_cast<std::size_t>(i) == si) break;
  }
  std::reverse(raw.begin(), raw.end());
  raw.front() = start;
  raw.back() = goal;
  // Line-of-sight pruning: from each kept point, jump to the farthest point still in free sight.
  result.path.push_back(raw.front());
  std::size_t anchor = 0;
  while (anchor + 1 < raw.size()) {
    std::size_t next = anchor + 1;
    for (std::size_t j = raw.size() - 1; j > anchor + 1; --j) {
      if (segmentFree(grid, raw[anchor], raw[j])) {
        next = j;
        break;
      }
    }
    result.path.push_back(raw[next]);
    anchor = next;
  }
  // Corners closer together than min_vertex_spacing (the search hugs the inflated boundary in
  // small steps) are merged where the shortcut stays clear of the inflated map: very short pieces
  // only make the warm start stiff.
  std::vector<Eigen::Vector3d> merged{result.path.front()};
  for (std::size_t i = 1; i + 1 < result.path.size(); ++i) {
    const bool close = (result.path[i] - merged.back()).norm() < config.min_vertex_spacing ||
                       (result.path[i + 1] - result.path[i]).norm() < config.min_vertex_spacing;
    const bool shortcut_clear = segmentFree(grid, merged.back(), result.path[i + 1]);
    if (!(close && shortcut_clear)) merged.push_back(result.path[i]);
  }
  merged.push_back(result.path.back());
  result.path = std::move(merged);
  result.status = GridPathStatus::kFound;
  return result;
}

}  // namespace gpa::map
