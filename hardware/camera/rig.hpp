// A camera rig: the depth and FPV cameras of a drone as the planner sees them, read from a rig file
// (assets/config/rigs/*.json, its schema beside them; hardware/README.md, Rig files). Each camera
// has pinhole intrinsics of its undistorted stream, the transform camera -> body (T_body_camera:
// a translation in metres in the body frame, x forward, y left, z up, and a rotation as a unit
// quaternion [w, x, y, z] or a 3 x 3 matrix, exactly one) and its nominal frame rate. The depth
// camera also has its unit: metres per count of its 16-bit stream (a RealSense D4xx's Z16: 0.001).
// The simulator's rig (sim.json) is the one gpa-eval's trials fly (a unit test holds them equal).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "planner/geometry/camera.hpp"

namespace gpa::camera {

struct RigCamera {
  geometry::CameraModel model;
  double rate_hz = 30.0;  // nominal: the simulator renders at it; a real stream's stall limit
};

struct Rig {
  std::string name;
  RigCamera depth;
  RigCamera fpv;
  double depth_unit_m = 0.001;  // metres per count of the 16-bit depth stream (0 = no return)
};

// A rig file that cannot be used (std::invalid_argument); what() names the file and the field
// ("rigs/d435.json: depth.intrinsics.fx: must be positive, got -1").
class RigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// `origin` names the text in errors. Unknown fields are errors (a misspelt key is not ignored).
Rig parseRig(std::string_view text, const std::string& origin);
Rig loadRig(const std::filesystem::path& file);  // missing or unreadable: RigError

// The folder of the shipped rigs (GPA_ASSETS_DIR/config/rigs, the environment variable first).
std::filesystem::path rigsDir();

}  // namespace gpa::camera
