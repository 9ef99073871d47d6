// Camera models and poses, with the conventions every part of the product uses (planner/README.md,
// Conventions):
// - camera frame: z forward (the optical axis), x right, y down;
// - body frame: x forward, y left, z up;
// - the default camera-to-body rotation maps camera z to body x, camera x to -body y and camera y
//   to -body z, with zero translation (a forward-looking camera at the body origin);
// - a pose is the body position in the world plus a unit quaternion [w, x, y, z] (body to world);
// - depth is metric and measured along the optical axis (z_camera), 0 = no return.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace gpa::geometry {

// Pinhole intrinsics of an undistorted image; pixel (u, v) = (fx x/z + cx, fy y/z + cy), with
// u to the right and v down, (0, 0) the centre of the top-left pixel.
struct PinholeIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 387.229;  // a RealSense D435 depth stream at 640 x 480 (the paper's drone)
  double fy = 387.229;
  double cx = 319.5;
  double cy = 239.5;
};

// The default camera-to-body transform (see the conventions above).
inline Eigen::Isometry3d defaultBodyFromCamera() {
  Eigen::Matrix3d r;
  // columns: camera x, y, z axes expressed in the body frame
  r << 0.0, 0.0, 1.0,  //
      -1.0, 0.0, 0.0,  //
      0.0, -1.0, 0.0;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  return t;
}

// A camera: intrinsics plus its extrinsic transform camera -> body (T_body_camera).
struct CameraModel {
  PinholeIntrinsics intrinsics;
  Eigen::Isometry3d body_from_camera = defaultBodyFromCamera();

  // Pixel of a point in the camera frame; false when behind the camera (z <= 0).
  bool project(const Eigen::Vector3d& p_camera, Eigen::Vector2d& pixel) const {
    if (!(p_camera.z() > 0.0)) return false;
    pixel.x() = intrinsics.fx * p_camera.x() / p_camera.z() + intrinsics.cx;
    pixel.y() = intrinsics.fy * p_camera.y() / p_camera.z() + intrinsics.cy;
    return true;
  }
  // The camera-frame point at pixel (u, v) and optical-axis depth z.
  Eigen::Vector3d backProject(double u, double v, double depth) const {
    return {(u - intrinsics.cx) / intrinsics.fx * depth,
            (v - intrinsics.cy) / intrinsics.fy * depth, depth};
  }
  bool inImage(const Eigen::Vector2d& pixel) const {
    return pixel.x() > -0.5 && pixel.y() > -0.5 && pixel.x() < intrinsics.width - 0.5 &&
           pixel.y() < intrinsics.height - 0.5;
  }
};

// A body pose in the world: position plus rotation body -> world.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  Eigen::Isometry3d worldFromBody() const {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.linear() = orientation.toRotationMatrix();
    t.translation() = position;
    return t;
  }
};

// Checks a camera and a pose; returns an empty string when valid, else what is wrong (e.g.
// "fx: must be positive", "q: not a unit quaternion").
std::string validate(const PinholeIntrinsics& k);
std::string validate(const Pose& pose);

}  // namespace gpa::geometry
