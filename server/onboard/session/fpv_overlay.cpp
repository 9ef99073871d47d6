#include "server/onboard/session/fpv_overlay.hpp"

namespace gpa::session {

std::vector<std::vector<Eigen::Vector2d>> projectPolyline(
    const geometry::CameraModel& camera, const Eigen::Isometry3d& camera_from_world,
    const std::vector<Eigen::Vector3d>& world_points, double near_m) {
  std::vector<std::vector<Eigen::Vector2d>> pieces;
  std::vector<Eigen::Vector2d> piece;
  auto add = [&](const Eigen::Vector3d& p_camera) {
    Eigen::Vector2d px;
    camera.project(p_camera, px);  // in front: z >= near_m > 0
    piece.push_back(px);
  };
  auto close = [&] {
    if (!piece.empty()) pieces.push_back(std::move(piece));
    piece.clear();
  };
  // The point where segment a-b meets the near plane (a and b on either side of it).
  auto crossing = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b) -> Eigen::Vector3d {
    const double s = (near_m - a.z()) / (b.z() - a.z());
    Eigen::Vector3d p = a + s * (b - a);
    p.z() = near_m;  // exactly on the plane, whatever the rounding
    return p;
  };
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < world_points.size(); ++i) {
    const Eigen::Vector3d p = camera_from_world * world_points[i];
    const bool in = p.z() >= near_m;
    if (i > 0) {
      const bool was_in = previous.z() >= near_m;
      if (was_in && !in) {
        add(crossing(previous, p));
        close();
      } else if (!was_in && in) {
        add(crossing(previous, p));
      }
    }
    if (in) add(p);
    previous = p;
  }
  close();
  return pieces;
}

}  // namespace gpa::session
