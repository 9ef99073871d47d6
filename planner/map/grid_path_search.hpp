// A collision-free polyline through the local grid: A* over the inflated occupancy (26-connected,
// unknown counts as free), then line-of-sight pruning. The optimiser needs a warm start that does
// not cross an obstacle: the depth camera sees only the front of a pillar, so the ESDF of a thin
// surface shell pushes a path that crosses it along the path, not around it (EGO-Planner searches
// with A* for the same reason). The topological path of the gaze intent replaces it where the
// operator's gaze gives one; this is the fallback, and gpa-plan's warm start on maps.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "planner/map/occupancy_grid.hpp"

namespace gpa::map {

struct GridPathSearchConfig {
  std::size_t max_expansions = 200000;  // give up beyond this many expanded voxels
  double heuristic_weight = 1.0;        // 1: optimal paths (admissible Euclidean heuristic)
  // A step into unknown space costs this many times a step into space seen free: unknown counts
  // as free, but a path the camera has seen is preferred (not one over a pillar's unseen top).
  double unknown_cost_factor = 2.0;
  double min_vertex_spacing = 0.5;  // m; closer corners are merged where the shortcut stays
                                    // clear of the inflated map
};

enum class GridPathStatus {
  kFound,
  kStartOutsideWindow,
  kGoalOutsideWindow,
  kGoalBlocked,
  kNoPath,
  kBudgetExceeded
};
const char* toString(GridPathStatus status);

struct GridPathResult {
  GridPathStatus status = GridPathStatus::kNoPath;
  std::vector<Eigen::Vector3d> path;  // start, pruned and merged corners, goal (kFound only)
  std::size_t expansions = 0;
};

// True if the straight segment a -> b crosses no inflated voxel (sampled at a quarter voxel).
bool segmentFree(const LocalOccupancyGrid& grid, const Eigen::Vector3d& a,
                 const Eigen::Vector3d& b);

// A* from start to goal on the inflated grid. The start voxel may itself be inflated (a vehicle
// close to a wall); the search then first leaves the inflated zone. The goal must not be.
GridPathResult searchGridPath(const LocalOccupancyGrid& grid, const Eigen::Vector3d& start,
                              const Eigen::Vector3d& goal, const GridPathSearchConfig& config = {});

}  // namespace gpa::map
