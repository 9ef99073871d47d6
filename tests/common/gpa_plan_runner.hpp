// Runs the gpa-plan executable as a user would (a problem file, or standard input) and reads its
// result back: shared by the gpa-plan tests.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/traj/polynomial_trajectory.hpp"

namespace gpa::test {

struct PlanRun {
  int exit_code = -1;
  std::string out, err;
};

inline std::string readTextFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Runs `exe` with `args` (already quoted as needed), standard error captured.
inline PlanRun runCommand(const std::string& exe, const std::string& args) {
  char err_path[] = "/tmp/gpa_plan_err_XXXXXX";
  const int fd_err = mkstemp(err_path);
  EXPECT_GE(fd_err, 0);
  close(fd_err);
  const std::string cmd = exe + " " + args + " 2>" + err_path;
  PlanRun run;
  FILE* pipe = popen(cmd.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) run.out.append(buf.data(), n);
  const int status = pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.err = readTextFile(err_path);
  unlink(err_path);
  return run;
}

// Runs gpa-plan on `input`, passed as a temporary file or on standard input.
inline PlanRun runGpaPlan(const std::string& exe, const std::string& input,
                          bool via_stdin = false) {
  char in_path[] = "/tmp/gpa_plan_in_XXXXXX";
  const int fd_in = mkstemp(in_path);
  EXPECT_GE(fd_in, 0);
  EXPECT_EQ(write(fd_in, input.data(), input.size()), static_cast<ssize_t>(input.size()));
  close(fd_in);
  PlanRun run = runCommand(exe, via_stdin ? std::string("< ") + in_path : std::string(in_path));
  unlink(in_path);
  return run;
}

inline nlohmann::json vec3(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// A fresh temporary folder for a test's files, removed afterwards (kept, and named, when the
// environment sets GPA_KEEP_TEST_FILES).
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/gpa_plan_test_XXXXXX";
    const char* made = mkdtemp(tmpl);
    EXPECT_NE(made, nullptr);
    path = made ? made : "/tmp";
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  ~TempDir() {
    if (std::getenv("GPA_KEEP_TEST_FILES")) {
      std::printf("kept %s\n", path.c_str());
    } else if (path != "/tmp") {
      std::filesystem::remove_all(path);
    }
  }
};

// A camera's intrinsics (and, when not the default, its T_body_camera) in gpa-plan's format.
inline nlohmann::json cameraJson(const geometry::CameraModel& camera) {
  const auto& k = camera.intrinsics;
  nlohmann::json j = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},
                      {"fy", k.fy},       {"cx", k.cx},         {"cy", k.cy}};
  if (!camera.body_from_camera.isApprox(geometry::defaultBodyFromCamera())) {
    nlohmann::json T = nlohmann::json::array();
    for (int r = 0; r < 4; ++r) {
      const auto& m = camera.body_from_camera.matrix();
      T.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
    }
    j["T_body_camera"] = T;
  }
  return j;
}

inline nlohmann::json poseJson(const geometry::Pose& pose) {
  const Eigen::Quaterniond& q = pose.orientation;
  return {{"p", vec3(pose.position)}, {"q", {q.w(), q.x(), q.y(), q.z()}}};
}

inline traj::Trajectory trajectoryFrom(const nlohmann::json& result) {
  std::vector<traj::Piece> pieces;
  for (const nlohmann::json& p : result.at("pieces")) {
    traj::Piece piece;
    piece.duration = p.at("duration").get<double>();
    for (int axis = 0; axis < 3; ++axis) {
      for (int k = 0; k < 6; ++k)
        piece.coeffs(k, axis) = p.at("coefficients").at(axis).at(k).get<double>();
    }
    pieces.push_back(piece);
  }
  return traj::Trajectory(pieces);
}

}  // namespace gpa::test
