// Rig files (hardware/camera/rig.hpp): the simulator's rig is the very cameras gpa-eval's trials
// fly; every shipped rig loads; a rotation given as a matrix equals the same one as a quaternion
// (built here from axis-angle, independently of the reader); every bad case is named by its field;
// and seeded byte mutations of a valid file either load or fail with a RigError, never otherwise.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <string>

#include "hardware/camera/rig.hpp"
#include "server/onboard/record/sim_drone.hpp"

namespace {

using gpa::camera::loadRig;
using gpa::camera::parseRig;
using gpa::camera::Rig;
using gpa::camera::RigError;
using nlohmann::json;

json validRig() {
  return json::parse(R"({
    "name": "bench",
    "depth": {"intrinsics": {"width": 320, "height": 240, "fx": 190, "fy": 191, "cx": 160, "cy": 120},
              "T_body_camera": {"translation": [0.1, 0, 0.02], "rotation_wxyz": [0.5, -0.5, 0.5, -0.5]},
              "rate_hz": 30, "unit_m": 0.001},
    "fpv": {"intrinsics": {"width": 640, "height": 480, "fx": 380, "fy": 380, "cx": 319.5, "cy": 239.5},
            "T_body_camera": {"translation": [0.1, 0.02, 0.03], "rotation_wxyz": [0.5, -0.5, 0.5, -0.5]},
            "rate_hz": 30}
  })");
}

std::string errorOf(const json& j) {
  try {
    parseRig(j.dump(), "bench.json");
  } catch (const RigError& e) {
    return e.what();
  }
  return "";
}

void expectSameCamera(const gpa::geometry::CameraModel& a, const gpa::geometry::CameraModel& b) {
  EXPECT_EQ(a.intrinsics.width, b.intrinsics.width);
  EXPECT_EQ(a.intrinsics.height, b.intrinsics.height);
  EXPECT_NEAR(a.intrinsics.fx, b.intrinsics.fx, 1e-9);
  EXPECT_NEAR(a.intrinsics.fy, b.intrinsics.fy, 1e-9);
  EXPECT_NEAR(a.intrinsics.cx, b.intrinsics.cx, 1e-9);
  EXPECT_NEAR(a.intrinsics.cy, b.intrinsics.cy, 1e-9);
  EXPECT_LT((a.body_from_camera.matrix() - b.body_from_camera.matrix()).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST(Rig, TheSimulatorsRigIsTheCamerasTrialsFly) {
  const Rig rig = loadRig(gpa::camera::rigsDir() / "sim.json");
  EXPECT_EQ(rig.name, "sim");
  expectSameCamera(rig.depth.model, gpa::eval::defaultDepthCamera());
  expectSameCamera(rig.fpv.model, gpa::eval::defaultFpvCamera());
  EXPECT_DOUBLE_EQ(rig.depth_unit_m, 0.001);
  EXPECT_DOUBLE_EQ(rig.depth.rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(rig.fpv.rate_hz, 30.0);
}

TEST(Rig, EveryShippedRigLoads) {
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(gpa::camera::rigsDir())) {
    const std::string name = e.path().filename().string();
    if (e.path().extension() != ".json" || name.ends_with(".schema.json")) continue;
    EXPECT_NO_THROW(loadRig(e.path())) << name;
    ++n;
  }
  EXPECT_GE(n, 1);
}

TEST(Rig, ARotationMatrixEqualsTheSameQuaternion) {
  // A camera pitched down 20 degrees: built from axis-angle, not from the reader's conversion.
  const Eigen::Matrix3d forward = gpa::geometry::defaultBodyFromCamera().linear();
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(20.0 * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix() * forward;
  const Eigen::Quaterniond q(r);
  json a = validRig(), b = validRig();
  a["fpv"]["T_body_camera"]["rotation_wxyz"] = {q.w(), q.x(), q.y(), q.z()};
  b["fpv"]["T_body_camera"].erase("rotation_wxyz");
  b["fpv"]["T_body_camera"]["rotation_matrix"] = {
      {r(0, 0), r(0, 1), r(0, 2)}, {r(1, 0), r(1, 1), r(1, 2)}, {r(2, 0), r(2, 1), r(2, 2)}};
  const Rig ra = parseRig(a.dump(), "a"), rb = parseRig(b.dump(), "b");
  expectSameCamera(ra.fpv.model, rb.fpv.model);
  // The optical axis (camera z) points forward and 20 degrees down in the body frame.
  const Eigen::Vector3d axis = rb.fpv.model.body_from_camera.linear() * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.x(), std::cos(20.0 * M_PI / 180.0), 1e-12);
  EXPECT_NEAR(axis.z(), -std::sin(20.0 * M_PI / 180.0), 1e-12);
  EXPECT_NEAR(rb.fpv.model.body_from_camera.translation().x(), 0.1, 1e-12);
}

// The schema beside the rigs lists what the reader accepts: every key the schema names is read
// (the reader refuses unknown keys), and every key of a rig using them all is in the schema.
TEST(Rig, TheSchemaListsWhatTheReaderAccepts) {
  std::ifstream in(gpa::camera::rigsDir() / "rig.schema.json");
  ASSERT_TRUE(in.good());
  const json schema = json::parse(in);
  EXPECT_EQ(schema.at("$schema"), "https://json-schema.org/draft/2020-12/schema");
  auto keys = [](const json& properties) {
    std::set<std::string> out;
    for (const auto& [k, v] : properties.items()) out.insert(k);
    return out;
  };
  const json& camera = schema.at("$defs").at("camera").at("properties");
  json full = validRig();
  full["$schema"] = "./rig.schema.json";
  full["description"] = "every key";
  EXPECT_EQ(keys(schema.at("properties")), keys(full));
  std::set<std::string> depth = keys(camera);
  depth.insert("unit_m");
  EXPECT_EQ(keys(schema.at("properties").at("depth").at("properties")), depth);
  EXPECT_EQ(depth, keys(full["depth"]));
  EXPECT_EQ(keys(camera), keys(full["fpv"]));
  EXPECT_EQ(keys(camera.at("intrinsics").at("properties")), keys(full["fpv"]["intrinsics"]));
  EXPECT_EQ(keys(camera.at("T_body_camera").at("properties")),
            (std::set<std::string>{"translation", "rotation_wxyz", "rotation_matrix"}));
  EXPECT_NO_THROW(parseRig(full.dump(), "full.json"));
}

TEST(Rig, EveryBadCaseIsNamed) {
  struct Case {
    const char* what;
    std::function<void(json&)> spoil;
    const char* error;
  };
  const std::vector<Case> cases = {
      {"missing name", [](json& j) { j.erase("name"); },
       "bench.json: name: missing required field"},
      {"empty name", [](json& j) { j["name"] = ""; }, "name:"},
      {"unknown key", [](json& j) { j["fpv"]["exposure"] = 1; }, "fpv.exposure: unknown field"},
      {"no depth", [](json& j) { j.erase("depth"); }, "depth: missing required field"},
      {"negative fx", [](json& j) { j["depth"]["intrinsics"]["fx"] = -1; },
       "depth.intrinsics.fx: must be positive, got -1"},
      {"NaN as a string", [](json& j) { j["depth"]["intrinsics"]["fy"] = "NaN"; },
       "depth.intrinsics.fy: expected a number"},
      {"null", [](json& j) { j["fpv"]["intrinsics"]["cx"] = nullptr; }, "fpv.intrinsics.cx"},
      {"zero width", [](json& j) { j["fpv"]["intrinsics"]["width"] = 0; },
       "fpv.intrinsics.width: 0 is outside 1..16384"},
      {"fractional width", [](json& j) { j["fpv"]["intrinsics"]["width"] = 640.5; },
       "fpv.intrinsics.width"},
      {"principal point off the image", [](json& j) { j["fpv"]["intrinsics"]["cx"] = 700; },
       "fpv.intrinsics.cx: 700.0 is outside -0.5..639.5"},
      {"not a unit quaternion",
       [](json& j) {
         j["fpv"]["T_body_camera"]["rotation_wxyz"] = {1, 0, 0, 0.2};
       },
       "fpv.T_body_camera.rotation_wxyz: not a unit quaternion"},
      {"three numbers for a quaternion",
       [](json& j) {
         j["fpv"]["T_body_camera"]["rotation_wxyz"] = {1, 0, 0};
       },
       "fpv.T_body_camera.rotation_wxyz: expected an array of 4 numbers"},
      {"two rotations",
       [](json& j) {
         j["depth"]["T_body_camera"]["rotation_matrix"] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
       },
       "depth.T_body_camera: rotation_wxyz and rotation_matrix both given"},
      {"no rotation", [](json& j) { j["depth"]["T_body_camera"].erase("rotation_wxyz"); },
       "depth.T_body_camera: missing rotation_wxyz or rotation_matrix"},
      {"a reflection",
       [](json& j) {
         j["depth"]["T_body_camera"].erase("rotation_wxyz");
         j["depth"]["T_body_camera"]["rotation_matrix"] = {{-1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
       },
       "depth.T_body_camera.rotation_matrix: not a rotation"},
      {"a shear",
       [](json& j) {
         j["depth"]["T_body_camera"].erase("rotation_wxyz");
         j["depth"]["T_body_camera"]["rotation_matrix"] = {{1, 0.1, 0}, {0, 1, 0}, {0, 0, 1}};
       },
       "depth.T_body_camera.rotation_matrix: not a rotation"},
      {"translation far away",
       [](json& j) {
         j["fpv"]["T_body_camera"]["translation"] = {20, 0, 0};
       },
       "fpv.T_body_camera.translation: is over 10 m"},
      {"translation of 2",
       [](json& j) {
         j["fpv"]["T_body_camera"]["translation"] = {0, 0};
       },
       "fpv.T_body_camera.translation: expected an array of 3 numbers"},
      {"zero rate", [](json& j) { j["fpv"]["rate_hz"] = 0; },
       "fpv.rate_hz: 0.0 is outside 0.1..1000.0"},
      {"no depth unit", [](json& j) { j["depth"].erase("unit_m"); },
       "depth.unit_m: missing required field"},
      {"a depth unit on the FPV camera", [](json& j) { j["fpv"]["unit_m"] = 0.001; },
       "fpv.unit_m: unknown field"},
      {"a depth unit of 2 m", [](json& j) { j["depth"]["unit_m"] = 2; },
       "depth.unit_m: 2.0 is outside"},
      {"an array", [](json& j) { j = json::array(); }, "bench.json: expected an object"},
  };
  for (const Case& c : cases) {
    json j = validRig();
    c.spoil(j);
    EXPECT_NE(errorOf(j).find(c.error), std::string::npos)
        << c.what << ": got \"" << errorOf(j) << "\"";
  }
  EXPECT_EQ(errorOf(validRig()), "");
}

TEST(Rig, MalformedTextAndMissingFilesAreNamed) {
  try {
    parseRig("{\"name\": ", "half.json");
    FAIL();
  } catch (const RigError& e) {
    EXPECT_NE(std::string(e.what()).find("half.json: not JSON"), std::string::npos) << e.what();
  }
  try {
    loadRig("/nonexistent/rig.json");
    FAIL();
  } catch (const RigError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.json: cannot be read"),
              std::string::npos);
  }
  EXPECT_THROW(parseRig(std::string(2 << 20, ' '), "big.json"), RigError);
}

// Seeded mutations (a byte replaced, dropped or repeated, up to eight of them): each either loads
// a rig that passes the checks or throws RigError, and nothing else.
TEST(Rig, MutatedFilesLoadOrFailWithARigError) {
  const std::string valid = validRig().dump(1);
  std::mt19937 rng(20261223);
  int loaded = 0, refused = 0;
  const std::string alphabet = "{}[]\":,.-+0123456789eE \\nultrfas_xyzw\xff\x00";
  for (int i = 0; i < 4000; ++i) {
    std::string s = valid;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < edits && !s.empty(); ++k) {
      const std::size_t at = rng() % s.size();
      switch (rng() % 3) {
        case 0:
          s[at] = alphabet[rng() % alphabet.size()];
          break;
        case 1:
          s.erase(at, 1);
          break;
        default:
          s.insert(at, 1, s[at]);
          break;
      }
    }
    try {
      const Rig r = parseRig(s, "mutated.json");
      EXPECT_GT(r.depth.model.intrinsics.fx, 0.0);
      EXPECT_NEAR(Eigen::Quaterniond(r.fpv.model.body_from_camera.linear()).norm(), 1.0, 1e-6);
      ++loaded;
    } catch (const RigError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("mutated.json: ", 0), 0u) << e.what();
      ++refused;
    }
  }
  EXPECT_GT(loaded, 0);  // some mutations are harmless (a digit changed)
  EXPECT_GT(refused, 1000);
}

}  // namespace
