#include "hardware/camera/rig.hpp"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hardware/json/field_reader.hpp"
#include "hardware/sim/scenario.hpp"

namespace gpa::camera {
namespace {

using fields::Field;
using nlohmann::json;

constexpr std::size_t kMaxRigBytes = 1 << 20;
constexpr int kMaxImageSide = 16384;

geometry::PinholeIntrinsics readIntrinsics(const Field& f) {
  f.allowOnly({"width", "height", "fx", "fy", "cx", "cy"});
  geometry::PinholeIntrinsics k;
  k.width = f["width"].integer(1, kMaxImageSide);
  k.height = f["height"].integer(1, kMaxImageSide);
  k.fx = f["fx"].positive();
  k.fy = f["fy"].positive();
  // The principal point lies on the image (a pixel centre's range, half a pixel beyond).
  k.cx = f["cx"].number(-0.5, k.width - 0.5);
  k.cy = f["cy"].number(-0.5, k.height - 0.5);
  if (const std::string e = geometry::validate(k); !e.empty()) f.fail(e);
  return k;
}

// Rotation camera -> body: a unit quaternion [w, x, y, z] (norm within 1e-6) or a 3 x 3 matrix of
// rows, orthonormal within 1e-6 with determinant +1.
Eigen::Matrix3d readRotation(const Field& t) {
  const bool quaternion = t.has("rotation_wxyz"), matrix = t.has("rotation_matrix");
  if (quaternion == matrix)
    t.fail(quaternion ? "rotation_wxyz and rotation_matrix both given: give one"
                      : "missing rotation_wxyz or rotation_matrix");
  if (quaternion) {
    const Field q = t["rotation_wxyz"];
    const Eigen::Vector4d wxyz = q.vec<4>();
    if (std::abs(wxyz.norm() - 1.0) > 1e-6) {
      std::ostringstream s;
      s << "not a unit quaternion (norm " << wxyz.norm() << ")";
      q.fail(s.str());
    }
    return Eigen::Quaterniond(wxyz[0], wxyz[1], wxyz[2], wxyz[3]).toRotationMatrix();
  }
  const Field m = t["rotation_matrix"];
  m.size(3, 3);
  Eigen::Matrix3d r;
  for (int i = 0; i < 3; ++i) r.row(i) = m[static_cast<std::size_t>(i)].vec<3>().transpose();
  const double off = (r * r.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (off > 1e-6 || r.determinant() < 0.0) {
    std::ostringstream s;
    s << "not a rotation (|R R^T - I| = " << off << ", det " << r.determinant() << ")";
    m.fail(s.str());
  }
  return r;
}

RigCamera readCamera(const Field& f, bool depth) {
  if (depth) {
    f.allowOnly({"intrinsics", "T_body_camera", "rate_hz", "unit_m"});
  } else {
    f.allowOnly({"intrinsics", "T_body_camera", "rate_hz"});
  }
  RigCamera c;
  c.model.intrinsics = readIntrinsics(f["intrinsics"]);
  const Field t = f["T_body_camera"];
  t.allowOnly({"translation", "rotation_wxyz", "rotation_matrix"});
  Eigen::Isometry3d body_from_camera = Eigen::Isometry3d::Identity();
  const Field translation = t["translation"];
  body_from_camera.translation() = translation.vec<3>();
  if (body_from_camera.translation().norm() > 10.0)
    translation.fail("is over 10 m from the body's origin");
  body_from_camera.linear() = readRotation(t);
  c.model.body_from_camera = body_from_camera;
  c.rate_hz = f["rate_hz"].number(0.1, 1000.0);
  return c;
}

}  // namespace

Rig parseRig(std::string_view text, const std::string& origin) {
  if (text.size() > kMaxRigBytes)
    throw RigError(origin + ": " + std::to_string(text.size()) + " bytes, over the limit of " +
                   std::to_string(kMaxRigBytes));
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    throw RigError(origin + ": not JSON: " + e.what());
  }
  try {
    const Field root(doc);
    root.allowOnly({"$schema", "name", "description", "depth", "fpv"});
    Rig rig;
    rig.name = root["name"].nonEmptyString(64);
    if (const auto d = root.find("description")) d->string(4096);
    rig.depth = readCamera(root["depth"], true);
    rig.depth_unit_m = root["depth"]["unit_m"].number(1e-6, 1.0);
    rig.fpv = readCamera(root["fpv"], false);
    return rig;
  } catch (const fields::FieldError& e) {
    throw RigError(origin + ": " + e.what());
  }
}

Rig loadRig(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RigError(file.string() + ": cannot be read (no such file, or no permission)");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw RigError(file.string() + ": read failed");
  return parseRig(text.view(), file.string());
}

std::filesystem::path rigsDir() {
  return std::filesystem::path(sim::assetsDir()) / "config" / "rigs";
}

}  // namespace gpa::camera
