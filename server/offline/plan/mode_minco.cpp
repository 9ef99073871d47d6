#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "planner/traj/minco.hpp"
#include "server/files/problem_io.hpp"
#include "server/offline/plan/problem_modes.hpp"

namespace gpa::server::problem {

using fields::Field;
using nlohmann::json;

json solveMinco(const Field& in) {
  in.allowOnly({"mode", "head", "tail", "waypoints", "durations"});
  const traj::BoundaryState head = stateFromArray(in["head"]);
  const traj::BoundaryState tail = stateFromArray(in["tail"]);
  const Field wp = in["waypoints"];
  const std::size_t waypoints = wp.size();
  const Field du = in["durations"];
  const std::size_t durations = du.size();
  if (durations != waypoints + 1) {
    du.fail("expected " + std::to_string(waypoints + 1) +
            " durations (one more than waypoints), got " + std::to_string(durations));
  }
  const int M = static_cast<int>(durations);
  Eigen::Matrix3Xd q(3, M - 1);
  Eigen::VectorXd T(M);
  for (int i = 0; i + 1 < M; ++i) q.col(i) = wp[static_cast<std::size_t>(i)].vec<3>();
  for (int i = 0; i < M; ++i) T(i) = du[static_cast<std::size_t>(i)].positive();
  traj::MincoS3 minco;
  minco.reset(head, tail, M);
  minco.setParameters(q, T);
  return {{"pieces", piecesJson(minco.trajectory())}, {"energy", minco.energy()}};
}

}  // namespace gpa::server::problem
