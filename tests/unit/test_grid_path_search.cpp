// The grid search that gives gpa-plan a collision-free warm start: it goes through the one gap
// of a wall, keeps every segment clear of the inflated map, prunes a free line to its two ends,
// and reports blocked, enclosed and out-of-window cases instead of a path.
#include <gtest/gtest.h>

#include "planner/map/grid_path_search.hpp"

namespace gpa::map {
namespace {

LocalGridConfig smallGrid() {
  LocalGridConfig c;
  c.size = Eigen::Vector3d(6.0, 6.0, 3.0);
  c.inflation_radius = 0.3;
  return c;
}

// Occupied voxels filling the box [lo, hi) (as a prior map would).
void fillBox(LocalOccupancyGrid& grid, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  std::vector<Eigen::Vector3f> pts;
  const double r = grid.resolution();
  for (double z = lo.z() + r / 2; z < hi.z(); z += r)
    for (double y = lo.y() + r / 2; y < hi.y(); y += r)
      for (double x = lo.x() + r / 2; x < hi.x(); x += r)
        pts.emplace_back(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  grid.markOccupied(pts);
}

TEST(GridPathSearch, AFreeLineIsPrunedToItsEnds) {
  LocalOccupancyGrid grid(smallGrid());
  grid.moveTo({0, 0, 1.5});
  const GridPathResult r = searchGridPath(grid, {-2, -1, 1.5}, {2, 1.5, 1.0});
  ASSERT_EQ(r.status, GridPathStatus::kFound);
  ASSERT_EQ(r.path.size(), 2u);
  EXPECT_TRUE(r.path.front().isApprox(Eigen::Vector3d(-2, -1, 1.5)));
  EXPECT_TRUE(r.path.back().isApprox(Eigen::Vector3d(2, 1.5, 1.0)));
}

TEST(GridPathSearch, GoesThroughTheOnlyGapOfAWallWithEverySegmentClear) {
  LocalOccupancyGrid grid(smallGrid());
  grid.moveTo({0, 0, 1.5});
  // a wall at x in [0, 0.2) across the window, with a 1.2 m wide gap at y in [1.2, 2.4)
  fillBox(grid, {0.0, -3.0, 0.0}, {0.2, 1.2, 3.0});
  fillBox(grid, {0.0, 2.4, 0.0}, {0.2, 3.0, 3.0});
  const Eigen::Vector3d start(-2, -1.5, 1.5), goal(2, -1.5, 1.5);
  EXPECT_FALSE(segmentFree(grid, start, goal));
  const GridPathResult r = searchGridPath(grid, start, goal);
  ASSERT_EQ(r.status, GridPathStatus::kFound);
  ASSERT_GE(r.path.size(), 3u);
  bool crossed_in_gap = false;
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) {
    const Eigen::Vector3d a = r.path[i], b = r.path[i + 1];
    for (double s = 0.0; s <= 1.0; s += 0.005)
      EXPECT_FALSE(grid.occupied(Eigen::Vector3d(a + s * (b - a)))) << "segment " << i;
    if ((a.x() - 0.1) * (b.x() - 0.1) <= 0.0) {
      const double y = a.y() + (b.y() - a.y()) * (0.1 - a.x()) / (b.x() - a.x());
      crossed_in_gap = y > 1.2 && y < 2.4;
    }
  }
  EXPECT_TRUE(crossed_in_gap);
  // The pruned path is no longer than the detour via the gap's centre line, and not shorter than
  // the straight line.
  double length = 0.0;
  for (std::size_t i = 0; i + 1 < r.path.size(); ++i) length += (r.path[i + 1] - r.path[i]).norm();
  const Eigen::Vector3d gap(0.1, 1.8, 1.5);
  EXPECT_LE(length, (gap - start).norm() + (goal - gap).norm() + 1e-9);
  EXPECT_GT(length, (goal - start).norm());
}

TEST(GridPathSearch, ReportsBlockedEnclosedAndOutsideCases) {
  LocalOccupancyGrid grid(smallGrid());
  grid.moveTo({0, 0, 1.5});
  fillBox(grid, {1.0, -0.5, 0.5}, {1.4, 0.5, 2.5});
  EXPECT_EQ(searchGridPath(grid, {-2, 0, 1.5}, {1.2, 0, 1.5}).status, GridPathStatus::kGoalBlocked);
  EXPECT_EQ(searchGridPath(grid, {-9, 0, 1.5}, {2, 0, 1.5}).status,
            GridPathStatus::kStartOutsideWindow);
  EXPECT_EQ(searchGridPath(grid, {-2, 0, 1.5}, {2, 9, 1.5}).status,
            GridPathStatus::kGoalOutsideWindow);
  // a sealed room around the goal
  LocalOccupancyGrid room(smallGrid());
  room.moveTo({0, 0, 1.5});
  fillBox(room, {0.5, -1.5, 0.0}, {2.5, -1.3, 3.0});
  fillBox(room, {0.5, 1.3, 0.0}, {2.5, 1.5, 3.0});
  fillBox(room, {0.5, -1.5, 0.0}, {0.7, 1.5, 3.0});
  fillBox(room, {2.3, -1.5, 0.0}, {2.5, 1.5, 3.0});
  fillBox(room, {0.5, -1.5, 0.0}, {2.5, 1.5, 0.2});
  fillBox(room, {0.5, -1.5, 2.8}, {2.5, 1.5, 3.0});
  EXPECT_EQ(searchGridPath(room, {-2, 0, 1.5}, {1.5, 0, 1.5}).status, GridPathStatus::kNoPath);
  GridPathSearchConfig tight;
  tight.max_expansions = 10;
  EXPECT_EQ(searchGridPath(room, {-2, 0, 1.5}, {1.5, 0, 1.5}, tight).status,
            GridPathStatus::kBudgetExceeded);
}

TEST(GridPathSearch, AStartInsideTheInflatedZoneGetsOut) {
  LocalOccupancyGrid grid(smallGrid());
  grid.moveTo({0, 0, 1.5});
  fillBox(grid, {0.0, -3.0, 0.0}, {0.2, 3.0, 3.0});  // a wall right next to the start
  const Eigen::Vector3d start(-0.15, 0.0, 1.5), goal(-2.0, 1.0, 1.5);
  ASSERT_TRUE(grid.inflated(start));
  const GridPathResult r = searchGridPath(grid, start, goal);
  ASSERT_EQ(r.status, GridPathStatus::kFound);
  for (const Eigen::Vector3d& p : r.path) EXPECT_FALSE(grid.occupied(p));
  EXPECT_TRUE(r.path.back().isApprox(goal));
}

}  // namespace
}  // namespace gpa::map
