#include "planner/map/depth_points.hpp"

#include <cmath>

namespace gpa::map {

std::vector<Eigen::Vector3f> depthToWorldPoints(const geometry::DepthImage& depth,
                                                const geometry::CameraModel& camera,
                                                const geometry::Pose& pose,
                                                const DepthPointsConfig& config) {
  const Eigen::Isometry3d world_from_camera = pose.worldFromBody() * camera.body_from_camera;
  const int step = config.pixel_skip < 1 ? 1 : config.pixel_skip;
  std::vector<Eigen::Vector3f> points;
  points.reserve(static_cast<size_t>(depth.width / step + 1) *
                 static_cast<size_t>(depth.height / step + 1));
  for (int v = 0; v < depth.height; v += step) {
    for (int u = 0; u < depth.width; u += step) {
      const double z = depth.at(u, v);
      if (!std::isfinite(z) || z <= 0.0) continue;
      const Eigen::Vector3d p_camera = camera.backProject(u, v, z);
      const double range = p_camera.norm();
      if (range < config.min_range || range > config.max_range) continue;
      points.push_back((world_from_camera * p_camera).cast<float>());
    }
  }
  return points;
}

}  // namespace gpa::map
