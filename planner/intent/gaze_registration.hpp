// Gaze registration g_I -> g_D (paper Sec. IV-A): the operator looks at the FPV image, Algorithm 1
// runs on the depth image, and the two cameras differ in intrinsics and extrinsics. The gaze
// pixel's ray from the FPV camera is followed until it meets the surface the depth camera
// measured (or reaches the maximum reliable perception range), and that point, projected into the
// depth image, is g_D. With identical cameras this is the identity.
#pragma once

#include <Eigen/Core>
#include <optional>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"

namespace gpa::intent {

struct RegistrationConfig {
  double min_range = 0.2;          // m along the gaze ray where the search starts
  double max_range = 4.5;          // m, the maximum reliable perception range (paper: 4.5 m)
  double step = 0.05;              // m, the march along the ray before bisection refines a hit
  double surface_tolerance = 0.3;  // m; a depth pixel this far in front of the ray point is an
                                   // occluding edge, not the surface the ray meets
};

struct GazeRegistration {
  Eigen::Vector2d depth_pixel = Eigen::Vector2d::Zero();  // g_D
  Eigen::Vector3d point_world = Eigen::Vector3d::Zero();  // where the gaze ray ends
  double range = 0.0;                                     // m along the FPV gaze ray
  bool hit_surface = false;     // false: no measured surface before max_range
  bool in_depth_image = false;  // false: g_D falls outside the depth image
};

// The gaze ray in the world: origin (the FPV camera centre) and unit direction.
struct Ray3 {
  Eigen::Vector3d origin;
  Eigen::Vector3d direction;
};
Ray3 gazeRay(const Eigen::Vector2d& fpv_pixel, const geometry::CameraModel& fpv,
             const geometry::Pose& pose);

// Range along `ray` (from config.min_range up to config.max_range) where it meets the surface the
// depth camera measured; nothing when it meets none. Used for the gaze ray and the RC direction.
// Throws std::invalid_argument when the depth image does not match the depth camera's size.
std::optional<double> surfaceAlongRay(const Ray3& ray, const geometry::CameraModel& depth_camera,
                                      const geometry::Pose& pose, const geometry::DepthImage& depth,
                                      const RegistrationConfig& config = {});

GazeRegistration registerGaze(const Eigen::Vector2d& fpv_pixel, const geometry::CameraModel& fpv,
                              const geometry::CameraModel& depth_camera, const geometry::Pose& pose,
                              const geometry::DepthImage& depth,
                              const RegistrationConfig& config = {});

}  // namespace gpa::intent
