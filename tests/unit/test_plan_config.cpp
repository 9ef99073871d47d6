// The planner config files: the shipped assets/config/planner.json equals the compiled-in
// defaults (so neither drifts), overrides apply, and bad files are named in the error. A replan
// problem's pose reads back to the bit (a snapshot reproduces its replan exactly).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "hardware/json/field_reader.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/plan_io.hpp"

using gpa::server::InputError;
using gpa::server::loadOptimizerConfig;
using gpa::server::parseOptimizerConfig;

TEST(PlanConfig, ShippedFileEqualsTheDefaults) {
  const gpa::traj::OptimizerConfig d;
  const gpa::traj::OptimizerConfig c =
      loadOptimizerConfig(GPA_SOURCE_DIR "/assets/config/planner.json");
  EXPECT_EQ(c.drone_radius, d.drone_radius);
  EXPECT_EQ(c.safety_margin, d.safety_margin);
  EXPECT_EQ(c.limits.v, d.limits.v);
  EXPECT_EQ(c.limits.a, d.limits.a);
  EXPECT_EQ(c.limits.j, d.limits.j);
  EXPECT_EQ(c.piece_length, d.piece_length);
  EXPECT_EQ(c.kappa, d.kappa);
  EXPECT_EQ(c.max_kappa, d.max_kappa);
  EXPECT_EQ(c.weights.energy, d.weights.energy);
  EXPECT_EQ(c.weights.time, d.weights.time);
  EXPECT_EQ(c.weights.feasibility, d.weights.feasibility);
  EXPECT_EQ(c.weights.collision, d.weights.collision);
  EXPECT_EQ(c.weights.visibility, d.weights.visibility);
  EXPECT_EQ(c.weights.uniformity, d.weights.uniformity);
  EXPECT_EQ(c.weights.speed, d.weights.speed);
  EXPECT_EQ(c.visibility.balls, d.visibility.balls);
  EXPECT_EQ(c.visibility.rho, d.visibility.rho);
  EXPECT_EQ(c.visibility.form, d.visibility.form);
  EXPECT_EQ(c.solver.memory, d.solver.memory);
  EXPECT_EQ(c.solver.g_epsilon, d.solver.g_epsilon);
  EXPECT_EQ(c.solver.past, d.solver.past);
  EXPECT_EQ(c.solver.delta, d.solver.delta);
  EXPECT_EQ(c.solver.max_iterations, d.solver.max_iterations);
  EXPECT_EQ(c.solver.max_linesearch, d.solver.max_linesearch);
  EXPECT_EQ(c.check.spacing, d.check.spacing);
  EXPECT_EQ(c.check.limit_tolerance, d.check.limit_tolerance);
  EXPECT_EQ(c.max_restarts, d.max_restarts);
  EXPECT_EQ(c.restart_collision_gain, d.restart_collision_gain);
  EXPECT_EQ(c.restart_iterations, d.restart_iterations);
}

TEST(PlanConfig, OverridesApplyOnTopOfTheBase) {
  const auto c = parseOptimizerConfig(
      R"({"weights":{"visibility":0},"visibility":{"form":"iros2021"},"kappa":20})");
  EXPECT_EQ(c.weights.visibility, 0.0);
  EXPECT_EQ(c.visibility.form, gpa::traj::VisibilityForm::kIros2021);
  EXPECT_EQ(c.kappa, 20);
  EXPECT_EQ(c.weights.collision, gpa::traj::PenaltyWeights{}.collision);
}

TEST(PlanConfig, ErrorsNameTheField) {
  auto message = [](const std::string& text) {
    try {
      parseOptimizerConfig(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(R"({"wieghts":{}})").find("wieghts: unknown field"), std::string::npos);
  EXPECT_NE(message(R"({"weights":{"time":-1}})").find("weights.time"), std::string::npos);
  EXPECT_NE(message(R"({"limits":{"v":"fast"}})").find("limits.v: expected a number, got \"fast\""),
            std::string::npos);
  EXPECT_NE(message(R"({"visibility":{"form":"cone"}})").find("visibility.form"),
            std::string::npos);
  EXPECT_NE(message(R"({"kappa":2.5})").find("kappa"), std::string::npos);
  EXPECT_NE(message("{not json").find("malformed JSON"), std::string::npos);
}

TEST(PlanConfig, MissingFileIsNamed) {
  try {
    loadOptimizerConfig("/nonexistent/planner.json");
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/planner.json"), std::string::npos);
  }
}

// optimizerConfigJson is parseOptimizerConfig's inverse: every field of a config unlike the
// defaults comes back (gpa-server's replan snapshots carry the config this way).
TEST(PlanConfig, WrittenConfigParsesBackToItself) {
  gpa::traj::OptimizerConfig c;
  c.drone_radius = 0.31;
  c.safety_margin = 0.07;
  c.limits = {2.5, 5.5, 25.0};
  c.piece_length = 0.8;
  c.kappa = 10;
  c.max_kappa = 40;
  c.weights.visibility = 0.0;
  c.weights.time = 17.5;
  c.visibility.balls = 12;
  c.visibility.rho = 0.6;
  c.visibility.form = gpa::traj::VisibilityForm::kIros2021;
  c.visibility.point_stride = 3;
  c.solver.memory = 9;
  c.solver.delta = 2e-4;
  c.solver.max_iterations = 123;
  c.check.spacing = 0.03;
  c.max_restarts = 2;
  c.restart_collision_gain = 3.0;
  c.restart_iterations = 20;
  const std::string text = gpa::server::optimizerConfigJson(c);
  const gpa::traj::OptimizerConfig back = parseOptimizerConfig(text);
  EXPECT_EQ(gpa::server::optimizerConfigJson(back), text);
  EXPECT_EQ(back.drone_radius, 0.31);
  EXPECT_EQ(back.visibility.form, gpa::traj::VisibilityForm::kIros2021);
  EXPECT_EQ(back.solver.max_iterations, 123);
  EXPECT_EQ(back.restart_iterations, 20);
  EXPECT_NE(text, gpa::server::optimizerConfigJson(gpa::traj::OptimizerConfig{}));
}

// A replan problem's filtered gaze ("fixation") and inline optimiser config are checked by name.
TEST(PlanConfig, ReplanFixationAndOptimizerErrorsNameTheField) {
  const std::string head =
      R"({"mode":"replan","throttle":0.5,"pose":{"p":[0,0,1],"q":[1,0,0,0]},)"
      R"("depth":{"image":"none.png","camera":{"width":64,"height":48,"fx":50,"fy":50,"cx":31.5,"cy":23.5}},)";
  auto error = [&](const std::string& rest) {
    try {
      gpa::server::solvePlanProblem(head + rest, {});
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error(R"("fixation":{"u":1,"v":2,"t":0,"state":"dreaming","support":3}})")
                .find("fixation.state"),
            std::string::npos);
  EXPECT_NE(error(R"("fixation":{"u":1,"v":2,"t":0,"state":"fixating","support":-1}})")
                .find("fixation.support"),
            std::string::npos);
  EXPECT_NE(error(R"("fixation":{"u":1,"t":0,"state":"fixating","support":1}})").find("fixation.v"),
            std::string::npos);
  EXPECT_NE(error(R"("fixation":{"u":1,"v":2,"t":0,"state":"fixating","support":1},"gaze":[]})")
                .find("give one of"),
            std::string::npos);
  EXPECT_NE(
      error(
          R"("fixation":{"u":1,"v":2,"t":0,"state":"fixating","support":1},"optimizer":{"kappa":0}})")
          .find("optimizer.kappa"),
      std::string::npos);
}

// A pose's quaternion as a machine wrote it (normalised once, as the simulator and a flight
// controller's attitude are) reads back to the bit: normalising such a quaternion again moves
// about a third of them by an ulp, and a replan snapshot then plans from a slightly other gaze ray.
// A hand-typed quaternion of four decimals is normalised.
TEST(PlanConfig, AMachineWrittenQuaternionReadsBackToTheBit) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  int moved_by_renormalising = 0;
  for (int i = 0; i < 1000; ++i) {
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    q.normalize();
    if (q.normalized().coeffs() != q.coeffs()) ++moved_by_renormalising;
    const nlohmann::json doc = {{"p", {1.0 / 3.0, -2.0, 0.5}}, {"q", {q.w(), q.x(), q.y(), q.z()}}};
    const gpa::geometry::Pose pose = gpa::server::problem::poseFromJson(gpa::fields::Field(doc));
    ASSERT_EQ(std::memcmp(pose.orientation.coeffs().data(), q.coeffs().data(), 4 * sizeof(double)),
              0)
        << "quaternion " << i << " [" << q.w() << ", " << q.x() << ", " << q.y() << ", " << q.z()
        << "] changed";
  }
  EXPECT_GT(moved_by_renormalising, 100);  // the case the test is about occurs
  const nlohmann::json typed = {{"p", {0, 0, 1}}, {"q", {0.7071, 0, 0, 0.7071}}};
  const gpa::geometry::Pose pose = gpa::server::problem::poseFromJson(gpa::fields::Field(typed));
  EXPECT_NEAR(pose.orientation.norm(), 1.0, 1e-15);
}
