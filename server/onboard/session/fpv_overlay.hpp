// Paths drawn on the FPV image (the trajectory's line strips of foxglove.ImageAnnotations): a
// world polyline clipped at the camera's near plane, then projected with the pinhole model
// (planner/geometry/camera.hpp: camera z forward, x right, y down). The projection of a straight
// segment in front of the camera is the straight segment between its ends' pixels, so every piece
// is exact wherever it runs, on the image or past its edges (the viewer clips it there). Points
// nearer than the near plane, which project arbitrarily far out (a path that starts at the
// camera), and points behind the camera are cut off at the plane itself.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "planner/geometry/camera.hpp"

namespace gpa::session {

// The near plane of the FPV overlay (m along the optical axis): the drone's own size; nearer,
// the path runs under the camera.
inline constexpr double kFpvOverlayNearM = 0.3;

// The pixels of `world_points` seen by `camera` at `camera_from_world`, in pieces: one piece per
// stretch of the polyline in front of the near plane (z >= near_m in the camera frame), each
// segment that crosses the plane cut exactly where it crosses. A single point in front gives a
// piece of one pixel.
std::vector<std::vector<Eigen::Vector2d>> projectPolyline(
    const geometry::CameraModel& camera, const Eigen::Isometry3d& camera_from_world,
    const std::vector<Eigen::Vector3d>& world_points, double near_m = kFpvOverlayNearM);

}  // namespace gpa::session
