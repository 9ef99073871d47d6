// Back-projection of a depth frame into world points: the input of the global map (and of
// anything else that wants the frame as a point cloud).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"

namespace gpa::map {

struct DepthPointsConfig {
  int pixel_skip = 2;      // use every pixel_skip-th pixel in u and v (1 = every pixel)
  double min_range = 0.1;  // m; returns nearer than this are dropped (sensor blind zone)
  double max_range = 4.5;  // m; returns farther than this are dropped (unreliable depth)
};

// World points of every valid return of `depth` (0 and non-finite depths are no return). The
// image must match the camera's width and height (checked by the caller).
std::vector<Eigen::Vector3f> depthToWorldPoints(const geometry::DepthImage& depth,
                                                const geometry::CameraModel& camera,
                                                const geometry::Pose& pose,
                                                const DepthPointsConfig& config = {});

}  // namespace gpa::map
