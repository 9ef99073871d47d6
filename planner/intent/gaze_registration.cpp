#include "planner/intent/gaze_registration.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gpa::intent {

Ray3 gazeRay(const Eigen::Vector2d& fpv_pixel, const geometry::CameraModel& fpv,
             const geometry::Pose& pose) {
  const Eigen::Isometry3d world_from_fpv = pose.worldFromBody() * fpv.body_from_camera;
  const Eigen::Vector3d d = fpv.backProject(fpv_pixel.x(), fpv_pixel.y(), 1.0);
  return {world_from_fpv.translation(), (world_from_fpv.linear() * d).normalized()};
}

std::optional<double> surfaceAlongRay(const Ray3& ray, const geometry::CameraModel& depth_camera,
                                      const geometry::Pose& pose, const geometry::DepthImage& depth,
                                      const RegistrationConfig& config) {
  if (depth.width != depth_camera.intrinsics.width ||
      depth.height != depth_camera.intrinsics.height ||
      depth.depth.size() !=
          static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)) {
    throw std::invalid_argument("depth image is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + ", the depth camera is " +
                                std::to_string(depth_camera.intrinsics.width) + " x " +
                                std::to_string(depth_camera.intrinsics.height));
  }
  const Eigen::Isometry3d depth_from_world =
      (pose.worldFromBody() * depth_camera.body_from_camera).inverse();
  // Signed gap between the measured surface and the ray point at range s (> 0: the point lies
  // beyond the surface); nothing when the depth pixel is invalid or outside the image.
  auto gap = [&](double s, double& out) {
    const Eigen::Vector3d q = depth_from_world * (ray.origin + s * ray.direction);
    Eigen::Vector2d px;
    if (!depth_camera.project(q, px) || !depth_camera.inImage(px)) return false;
    const float z =
        depth.at(static_cast<int>(std::lround(px.x())), static_cast<int>(std::lround(px.y())));
    if (!(z > 0.0f) || !std::isfinite(z)) return false;
    out = q.z() - z;
    return true;
  };
  double prev_s = config.min_range;
  for (double s = config.min_range; s <= config.max_range + 1e-9; s += config.step) {
    double g = 0.0;
    if (gap(s, g) && g >= 0.0 && g <= config.surface_tolerance + config.step) {
      // Bisection between the last point in front of the surface and this one.
      double lo = prev_s, hi = s;
      for (int i = 0; i < 20; ++i) {
        const double mid = 0.5 * (lo + hi);
        double gm = 0.0;
        if (gap(mid, gm) && gm >= 0.0) {
          hi = mid;
        } else {
          lo = mid;
        }
      }
      return hi;
    }
    prev_s = s;
  }
  return std::nullopt;
}

GazeRegistration registerGaze(const Eigen::Vector2d& fpv_pixel, const geometry::CameraModel& fpv,
                              const geometry::CameraModel& depth_camera, const geometry::Pose& pose,
                              const geometry::DepthImage& depth, const RegistrationConfig& config) {
  const Ray3 ray = gazeRay(fpv_pixel, fpv, pose);
  GazeRegistration r;
  const std::optional<double> surface = surfaceAlongRay(ray, depth_camera, pose, depth, config);
  r.range = surface.value_or(config.max_range);
  r.hit_surface = surface.has_value();
  r.point_world = ray.origin + r.range * ray.direction;
  const Eigen::Vector3d q =
      (pose.worldFromBody() * depth_camera.body_from_camera).inverse() * r.point_world;
  r.in_depth_image = depth_camera.project(q, r.depth_pixel) && depth_camera.inImage(r.depth_pixel);
  return r;
}

}  // namespace gpa::intent
