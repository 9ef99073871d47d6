// Topological path generation (paper Sec. IV, Algorithm 1). A breadth-first search over the depth
// image starts at the registered gaze g_D; at each in-range pixel not yet clustered it grows a
// DBSCAN cluster, then tests the cluster's image bounding box against g_D:
// - the box holds g_D: a hit cluster c^i (the gaze passes through or onto it, e.g. a ring);
// - the first cluster whose box does not: the first margin cluster c_m1;
// - a later one whose box, merged with c_m1's, holds g_D: the second margin c_m2, and the search
//   stops (the gaze passes between c_m1 and c_m2).
// The clusters' centres, projected onto the gaze line g_B, are the topological waypoints, and
// start -> waypoints -> local target is the topological path the optimiser starts from.
//
// DBSCAN on a depth image, in metric terms: every stride-th pixel in the perception range is
// back-projected to a 3-D point, and DBSCAN (dbscan.hpp) runs on those points with the eps-ball in
// 3-D, exactly as on any point cloud: a core point has at least `min_points` points within `eps`
// metres (itself included), and clusters are what steps of at most eps join. Surfaces separated
// by more than eps (a pillar 1 m in front of a wall) fall apart; a gap narrower than eps (too
// narrow for the drone anyway) does not, even where the image does not show the two sides side by
// side (a wall behind a thin pole). Clusters smaller than `min_cluster_area` square metres of
// surface (each sample covers (stride z / f)^2) are noise, so the threshold does not depend on the
// distance. The floor is removed first (ground_height). The authors' code replaces DBSCAN by
// region growing; we implement the paper.
//
// Cost: DBSCAN once per frame over the frame's points (its grid method keeps it near linear); the
// BFS walks square rings around g_D (the order in which a BFS on the unobstructed 8-connected grid
// dequeues samples); a cluster found is its DBSCAN cluster, claimed whole. BM_TopologicalPath
// measures it on 640 x 480 (planner/README.md, Measured performance).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/intent/dbscan.hpp"

namespace gpa::intent {

struct TopologicalPathConfig {
  double min_depth = 0.2;          // m: the perception range [min_depth, max_depth]; pixels outside
  double max_depth = 4.5;          //    it are not obstacles (the paper's "maximum reliable range")
  int pixel_stride = 2;            // Algorithm 1 samples every stride-th pixel in u and v (1: all)
  double eps = 0.2;                // m, DBSCAN's eps between back-projected points
  int min_points = 5;              // DBSCAN's minPts: a core point has this many points within eps
                                   // (itself included); a surface at 4.5 m, sampled every 2nd
                                   // pixel of the 320 x 240 stream, has about 60
  double min_cluster_area = 0.02;  // m^2 of surface; smaller clusters are noise (speckle, dust)
  // Points whose world z lies below this are ground, not obstacles: a floor would otherwise join
  // every pillar standing on it into one cluster. Empty: no ground removal.
  std::optional<double> ground_height = 0.1;
  double min_waypoint_spacing = 0.3;  // m along g_B: waypoints closer than this are merged, and
                                      // none lies within it of the start or the local target
};

// Empty when valid, else what is wrong ("eps: must be positive").
std::string validate(const TopologicalPathConfig& config);

enum class ClusterRole { kHit, kMargin1, kMargin2 };
const char* toString(ClusterRole role);

struct Cluster {
  ClusterRole role = ClusterRole::kHit;
  Eigen::Vector4i bbox = Eigen::Vector4i::Zero();  // u0, v0, u1, v1: depth-image pixels, inclusive
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // world frame: the centroid of its points
  int points = 0;                                    // member samples (every stride-th pixel)
  double area = 0.0;                                 // m^2 of surface the members cover
};

// The result of Algorithm 1: the cluster set C in the order found, and how the search ended.
struct TopologyClusters {
  std::vector<Cluster> clusters;
  bool found_margin2 = false;  // the merge test succeeded and the search stopped there
  int visited = 0;             // samples the BFS visited (every stride-th pixel)
  int dbscan_runs = 0;         // clusters grown from core anchors (too-small ones included)
};

// Algorithm 1 with its buffers preallocated for one image size (reallocated when it changes).
class TopologicalPathGenerator {
 public:
  explicit TopologicalPathGenerator(
      const TopologicalPathConfig& config = {});  // throws std::invalid_argument
  const TopologicalPathConfig& config() const { return config_; }

  // Algorithm 1 on `depth` (seen by `depth_camera` at `pose`) from g_D. Throws
  // std::invalid_argument when the image does not match the camera or g_D lies outside the image.
  const TopologyClusters& generate(const geometry::DepthImage& depth,
                                   const geometry::CameraModel& depth_camera,
                                   const geometry::Pose& pose, const Eigen::Vector2d& g_D);

 private:
  // One frame's samples on a grid padded by one sample on every side (padding and samples that
  // are not obstacle points hold NaN), their points, and DBSCAN on them.
  void prepare(const geometry::DepthImage& depth, const geometry::CameraModel& camera,
               const geometry::Pose& pose);
  // Claims the DBSCAN cluster of the core anchor sample (with its border points still free).
  void cluster(int anchor, Cluster& out);

  TopologicalPathConfig config_;
  TopologyClusters result_;
  int grid_w_ = 0, grid_h_ = 0, padded_w_ = 0;
  std::vector<float> z_;                 // depth per padded sample (NaN: not an obstacle point)
  std::vector<std::uint8_t> core_;       // 1: a core point
  std::vector<std::uint8_t> clustered_;  // 1: a member of a cluster ("labelled clustered")
  std::vector<float> ray_x_,
      ray_y_;  // (u - cx) / fx per padded column, (v - cy) / fy per padded row
  std::vector<float> points_x_, points_y_, points_z_;  // the obstacle points, camera frame
  std::vector<std::int32_t> point_sample_;             // a point's padded sample
  std::vector<std::int32_t> point_of_sample_;          // a padded sample's point, or -1
  Dbscan dbscan_;
  Eigen::Isometry3d world_from_camera_ = Eigen::Isometry3d::Identity();
  double fx_ = 1.0, fy_ = 1.0;
};

// The topological waypoints and path: the centres of C projected onto g_B, the line from `start`
// (the drone) through `gaze_point` (g_D's 3-D point), kept between the start and the local target
// (at least min_waypoint_spacing from both and from each other), ordered along the line.
struct TopologicalPath {
  std::vector<Eigen::Vector3d> waypoints;
  std::vector<Eigen::Vector3d> path;  // start, waypoints..., local target
};
TopologicalPath topologicalPath(const std::vector<Cluster>& clusters, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& gaze_point,
                                const Eigen::Vector3d& local_target, double min_waypoint_spacing);

}  // namespace gpa::intent
