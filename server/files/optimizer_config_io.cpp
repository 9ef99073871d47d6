#include "server/files/optimizer_config_io.hpp"

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hardware/json/field_reader.hpp"
#include "server/files/problem_io.hpp"

namespace gpa::server {

using fields::Field;
using nlohmann::json;

namespace problem {

void applyWeights(const Field& w, traj::PenaltyWeights& weights) {
  w.allowOnly({"energy", "time", "feasibility", "collision", "visibility", "uniformity", "speed"});
  weights.energy = w.nonNegativeOr("energy", weights.energy);
  weights.time = w.nonNegativeOr("time", weights.time);
  weights.feasibility = w.nonNegativeOr("feasibility", weights.feasibility);
  weights.collision = w.nonNegativeOr("collision", weights.collision);
  weights.visibility = w.nonNegativeOr("visibility", weights.visibility);
  weights.uniformity = w.nonNegativeOr("uniformity", weights.uniformity);
  weights.speed = w.nonNegativeOr("speed", weights.speed);
}

void applyLimits(const Field& l, traj::DynamicLimits& limits) {
  l.allowOnly({"v", "a", "j"});
  limits.v = l.positiveOr("v", limits.v);
  limits.a = l.positiveOr("a", limits.a);
  limits.j = l.positiveOr("j", limits.j);
}

// A planner config document (every key optional) applied on top of `c`.
traj::OptimizerConfig applyOptimizerConfig(const Field& j, traj::OptimizerConfig c) {
  j.allowOnly({"drone_radius", "safety_margin", "limits", "piece_length", "kappa", "max_kappa",
               "weights", "visibility", "solver", "check", "max_restarts", "restart_collision_gain",
               "restart_iterations"});
  constexpr int kMaxCount = 1000000;
  c.drone_radius = j.positiveOr("drone_radius", c.drone_radius);
  c.safety_margin = j.nonNegativeOr("safety_margin", c.safety_margin);
  if (const auto l = j.find("limits")) applyLimits(*l, c.limits);
  c.piece_length = j.positiveOr("piece_length", c.piece_length);
  auto integer = [&](const Field& f, const char* key, int& target, int lo) {
    if (const auto v = f.find(key)) target = v->integer(lo, kMaxCount);
  };
  integer(j, "kappa", c.kappa, 1);
  integer(j, "max_kappa", c.max_kappa, 1);
  if (const auto w = j.find("weights")) applyWeights(*w, c.weights);
  if (const auto v = j.find("visibility")) {
    v->allowOnly({"balls", "rho", "form", "point_stride"});
    integer(*v, "point_stride", c.visibility.point_stride, 1);
    integer(*v, "balls", c.visibility.balls, 2);
    c.visibility.rho = v->positiveOr("rho", c.visibility.rho);
    if (const auto form = v->find("form")) {
      c.visibility.form = form->oneOf<traj::VisibilityForm>(
          {{"ratio", traj::VisibilityForm::kRatio}, {"iros2021", traj::VisibilityForm::kIros2021}});
    }
  }
  if (const auto s = j.find("solver")) {
    s->allowOnly({"memory", "g_epsilon", "past", "delta", "max_iterations", "max_linesearch"});
    integer(*s, "memory", c.solver.memory, 1);
    c.solver.g_epsilon = s->nonNegativeOr("g_epsilon", c.solver.g_epsilon);
    integer(*s, "past", c.solver.past, 0);
    c.solver.delta = s->nonNegativeOr("delta", c.solver.delta);
    integer(*s, "max_iterations", c.solver.max_iterations, 0);
    integer(*s, "max_linesearch", c.solver.max_linesearch, 1);
  }
  if (const auto k = j.find("check")) {
    k->allowOnly({"spacing", "limit_tolerance"});
    c.check.spacing = k->positiveOr("spacing", c.check.spacing);
    c.check.limit_tolerance = k->nonNegativeOr("limit_tolerance", c.check.limit_tolerance);
  }
  integer(j, "max_restarts", c.max_restarts, 0);
  c.restart_collision_gain = j.positiveOr("restart_collision_gain", c.restart_collision_gain);
  integer(j, "restart_iterations", c.restart_iterations, 1);
  return c;
}

}  // namespace problem

traj::OptimizerConfig parseOptimizerConfig(const std::string& json_text, traj::OptimizerConfig c) {
  const json j = problem::parseDocument(json_text, "config");
  if (!j.is_object()) throw InputError("config: expected an object");
  try {
    return problem::applyOptimizerConfig(Field(j), c);
  } catch (const fields::FieldError& e) {
    throw InputError(e.what());
  }
}

traj::OptimizerConfig loadOptimizerConfig(const std::string& path, traj::OptimizerConfig base) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open config file");
  std::stringstream ss;
  ss << in.rdbuf();
  try {
    return parseOptimizerConfig(ss.str(), base);
  } catch (const InputError& e) {
    throw InputError(path + ": " + e.what());
  }
}

std::string optimizerConfigJson(const traj::OptimizerConfig& c) {
  const char* form = c.visibility.form == traj::VisibilityForm::kRatio ? "ratio" : "iros2021";
  return json{
      {"drone_radius", c.drone_radius},
      {"safety_margin", c.safety_margin},
      {"limits", {{"v", c.limits.v}, {"a", c.limits.a}, {"j", c.limits.j}}},
      {"piece_length", c.piece_length},
      {"kappa", c.kappa},
      {"max_kappa", c.max_kappa},
      {"weights",
       {{"energy", c.weights.energy},
        {"time", c.weights.time},
        {"feasibility", c.weights.feasibility},
        {"collision", c.weights.collision},
        {"visibility", c.weights.visibility},
        {"uniformity", c.weights.uniformity},
        {"speed", c.weights.speed}}},
      {"visibility",
       {{"balls", c.visibility.balls},
        {"rho", c.visibility.rho},
        {"form", form},
        {"point_stride", c.visibility.point_stride}}},
      {"solver",
       {{"memory", c.solver.memory},
        {"g_epsilon", c.solver.g_epsilon},
        {"past", c.solver.past},
        {"delta", c.solver.delta},
        {"max_iterations", c.solver.max_iterations},
        {"max_linesearch", c.solver.max_linesearch}}},
      {"check", {{"spacing", c.check.spacing}, {"limit_tolerance", c.check.limit_tolerance}}},
      {"max_restarts", c.max_restarts},
      {"restart_collision_gain", c.restart_collision_gain},
      {"restart_iterations", c.restart_iterations}}
      .dump();
}

}  // namespace gpa::server
