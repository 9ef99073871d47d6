// gpa-plan as a user runs it: the executable, JSON in and out. minco mode against the unique
// minimum-jerk spline (a KKT solve, tests/common/minco_oracle.hpp) for M = 1..40; optimize mode on
// seeded slaloms it has never seen, checked against the true geometry here; bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "common/gpa_plan_runner.hpp"
#include "common/minco_oracle.hpp"
#include "common/scenes.hpp"

using Eigen::Vector3d;
using nlohmann::json;

namespace {

using gpa::test::PlanRun;
using gpa::test::readTextFile;
using gpa::test::trajectoryFrom;
using gpa::test::vec3;

PlanRun runGpaPlan(const std::string& input, bool via_stdin = false) {
  return gpa::test::runGpaPlan(GPA_PLAN_EXE, input, via_stdin);
}

json state(const Eigen::Matrix3d& s) { return {vec3(s.col(0)), vec3(s.col(1)), vec3(s.col(2))}; }

json slalomProblem(const gpa::test::Scene& scene) {
  json obstacles = json::array();
  for (const auto& c : scene.field.cylinders) {
    obstacles.push_back({{"type", "cylinder"},
                         {"center", {c.center.x(), c.center.y()}},
                         {"radius", c.radius},
                         {"z", {c.z_min, c.z_max}}});
  }
  json path = json::array();
  for (const auto& p : scene.problem.path) path.push_back(vec3(p));
  return {{"mode", "optimize"},
          {"start", {{"p", vec3(scene.problem.start.col(0))}, {"v", {0, 0, 0}}, {"a", {0, 0, 0}}}},
          {"target", vec3(scene.problem.target)},
          {"path", path},
          {"desired_speed", scene.problem.desired_speed},
          {"obstacles", obstacles}};
}

// Clearance to the true cylinders, computed here: horizontal distance to the axis minus radius.
double clearance(const gpa::traj::Trajectory& t, const gpa::test::Scene& scene) {
  double best = 1e9;
  for (double s = 0.0; s <= t.duration(); s += 0.002) {
    const Vector3d p = t.position(s);
    for (const auto& c : scene.field.cylinders) {
      best = std::min(best, std::hypot(p.x() - c.center.x(), p.y() - c.center.y()) - c.radius);
    }
  }
  return best;
}

double maxSpeed(const gpa::traj::Trajectory& t) {
  double best = 0.0;
  for (double s = 0.0; s <= t.duration(); s += 0.002) best = std::max(best, t.velocity(s).norm());
  return best;
}

}  // namespace

TEST(GpaPlan, MincoModeEqualsTheUniqueMinimumJerkSpline) {
  for (int M = 1; M <= 40; ++M) {
    const gpa::test::MincoProblem p =
        gpa::test::randomMincoProblem(M, 1000u + static_cast<unsigned>(M));
    json waypoints = json::array();
    for (int i = 0; i + 1 < M; ++i) waypoints.push_back(vec3(p.q.col(i)));
    json durations = json::array();
    for (int i = 0; i < M; ++i) durations.push_back(p.T(i));
    const json problem = {{"mode", "minco"},
                          {"head", state(p.head)},
                          {"tail", state(p.tail)},
                          {"waypoints", waypoints},
                          {"durations", durations}};
    const PlanRun run = runGpaPlan(problem.dump());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const json result = json::parse(run.out);
    const Eigen::MatrixX3d truth = gpa::test::kktMinimumJerkCoefficients(p.head, p.tail, p.q, p.T);
    const double scale = truth.cwiseAbs().maxCoeff();
    ASSERT_EQ(result.at("pieces").size(), static_cast<size_t>(M));
    double worst = 0.0;
    for (int i = 0; i < M; ++i) {
      const json& piece = result["pieces"][static_cast<size_t>(i)];
      EXPECT_DOUBLE_EQ(piece["duration"].get<double>(), p.T(i));
      for (int axis = 0; axis < 3; ++axis) {
        for (int k = 0; k < 6; ++k) {
          const double got =
              piece["coefficients"][static_cast<size_t>(axis)][static_cast<size_t>(k)]
                  .get<double>();
          worst = std::max(worst, std::abs(got - truth(6 * i + k, axis)) / scale);
        }
      }
    }
    EXPECT_LE(worst, 1e-8) << "M = " << M;
    const double energy = gpa::test::jerkEnergyFromGram(truth, p.T);
    EXPECT_LE(std::abs(result["energy"].get<double>() - energy) / energy, 1e-8) << "M = " << M;
  }
}

TEST(GpaPlan, OptimizeIsSafeOnSlalomsItHasNeverSeen) {
  for (unsigned seed = 201; seed <= 206; ++seed) {
    const gpa::test::Scene scene = gpa::test::randomSlalom(seed, 5);
    const PlanRun run = runGpaPlan(slalomProblem(scene).dump());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const json result = json::parse(run.out);
    const gpa::traj::Trajectory t = trajectoryFrom(result);
    EXPECT_NE(result["status"], "infeasible") << "seed " << seed;
    EXPECT_GE(clearance(t, scene), 0.2) << "seed " << seed;
    EXPECT_LE(maxSpeed(t), 1.05 * scene.problem.desired_speed) << "seed " << seed;
    EXPECT_LT((t.position(t.duration()) - scene.problem.target).norm(), 1e-6);
    EXPECT_LT(t.velocity(t.duration()).norm(), 1e-6);
    for (const char* key : {"min_clearance", "max_v", "max_a", "max_j", "collision_free"}) {
      EXPECT_TRUE(result["check"].contains(key)) << key;
    }
    for (const char* key : {"iterations", "solve_ms", "cost"})
      EXPECT_TRUE(result.contains(key)) << key;
  }
}

TEST(GpaPlan, OptimizeHonoursTheWarmStartTopology) {
  for (unsigned seed = 301; seed <= 303; ++seed) {
    gpa::test::Scene scene = gpa::test::randomSlalom(seed, 4);
    for (const auto& c : scene.field.cylinders) {
      const double side = c.center.y() > 0 ? 1.0 : -1.0;  // the side the straight line avoids
      scene.problem.path.push_back(
          Vector3d(c.center.x(), c.center.y() + side * (c.radius + 0.45), 1.0));
    }
    const PlanRun run = runGpaPlan(slalomProblem(scene).dump());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    const gpa::traj::Trajectory t = trajectoryFrom(json::parse(run.out));
    EXPECT_GE(clearance(t, scene), 0.2);
    for (const auto& c : scene.field.cylinders) {
      const double side = c.center.y() > 0 ? 1.0 : -1.0;
      bool crossed = false;
      for (double s = 0.0; s <= t.duration(); s += 0.002) {
        const Vector3d p = t.position(s);
        if (std::abs(p.x() - c.center.x()) < 0.01) {
          crossed = true;
          EXPECT_GT((p.y() - c.center.y()) * side, c.radius) << "seed " << seed;
        }
      }
      EXPECT_TRUE(crossed);
    }
  }
}

TEST(GpaPlan, ReadsStandardInput) {
  const PlanRun run = runGpaPlan(
      R"({"mode":"minco","head":[[0,0,0],[0,0,0],[0,0,0]],"tail":[[1,0,0],[0,0,0],[0,0,0]],"waypoints":[],"durations":[1]})",
      true);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // The rest-to-rest minimum-jerk polynomial over 1 m in 1 s: 10 t^3 - 15 t^4 + 6 t^5.
  const json c = json::parse(run.out)["pieces"][0]["coefficients"][0];
  EXPECT_NEAR(c[3].get<double>(), 10.0, 1e-12);
  EXPECT_NEAR(c[4].get<double>(), -15.0, 1e-12);
  EXPECT_NEAR(c[5].get<double>(), 6.0, 1e-12);
}

TEST(GpaPlan, BadInputNamesTheOffendingField) {
  const std::string head = R"("head":[[0,0,0],[0,0,0],[0,0,0]],"tail":[[1,0,0],[0,0,0],[0,0,0]])";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"{", "malformed JSON"},
      {R"({"mode":"fly"})", "mode: unknown mode 'fly'"},
      {R"({"head":[]})", "mode: missing required field"},
      {R"({"mode":"minco",)" + head + R"(,"waypoints":[[0,0]],"durations":[1,1]})", "waypoints[0]"},
      {R"({"mode":"minco",)" + head + R"(,"waypoints":[],"durations":[-1]})",
       "durations[0]: must be positive, got -1"},
      {R"({"mode":"minco",)" + head + R"(,"waypoints":[],"durations":[1,2]})",
       "durations: expected 1"},
      {R"({"mode":"minco","head":[[0,0,0],[0,"x",0],[0,0,0]],"tail":[[1,0,0],[0,0,0],[0,0,0]],"waypoints":[],"durations":[1]})",
       "head[1][1]: expected a number, got \"x\""},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1]})",
       "desired_speed: missing required field"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1],"desired_speed":1,"obstacles":[{"type":"cone"}]})",
       "obstacles[0].type: unknown obstacle type 'cone'"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1],"desired_speed":1,"obstacles":[{"type":"sphere","center":[1,1,1]}]})",
       "obstacles[0].radius: missing required field"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[0,0,1],"desired_speed":1})",
       "target coincides"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1],"desired_speed":1,"weights":{"tiem":1}})",
       "weights.tiem: unknown field (energy, time, feasibility, collision, visibility, uniformity, "
       "speed)"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1],"desired_speed":1e999})",
       "number overflow"},
      {R"({"mode":"optimize","start":{"p":[0,0,1]},"target":[5,0,1],"desired_speed":-2})",
       "desired_speed: must be positive, got -2"},
  };
  for (const auto& [input, expected] : cases) {
    const PlanRun run = runGpaPlan(input);
    EXPECT_NE(run.exit_code, 0) << input;
    EXPECT_NE(run.err.find(expected), std::string::npos) << input << " -> " << run.err;
    EXPECT_TRUE(run.out.empty()) << input;
  }
}

TEST(GpaPlan, MissingProblemFileIsNamed) {
  const PlanRun run = gpa::test::runCommand(GPA_PLAN_EXE, "/nonexistent/problem.json");
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("/nonexistent/problem.json"), std::string::npos) << run.err;
  EXPECT_TRUE(run.out.empty());
}
