#include "server/onboard/record/sim_drone.hpp"

#include <algorithm>

namespace gpa::eval {

geometry::CameraModel defaultDepthCamera(int width, int height) {
  geometry::CameraModel c;
  const double scale = width / 640.0;  // the D435's 640 x 480 stream, binned
  c.intrinsics.width = width;
  c.intrinsics.height = height;
  c.intrinsics.fx = c.intrinsics.fy = 387.229 * scale;
  c.intrinsics.cx = (width - 1) / 2.0;
  c.intrinsics.cy = (height - 1) / 2.0;
  return c;
}

geometry::CameraModel defaultFpvCamera() {
  geometry::CameraModel c;
  c.intrinsics.fx = c.intrinsics.fy = 380.0;  // a little wider than the depth camera
  c.body_from_camera.translation() =
      Eigen::Vector3d(0.0, 0.02, 0.03);  // body x forward, y left, z up
  return c;
}

sim::DepthNoise defaultDepthNoise() {
  sim::DepthNoise n;
  n.sigma_1m = 0.005;  // D435-like
  n.dropout = 0.01;
  return n;
}

runtime::RuntimeConfig scenarioRuntimeConfig(const sim::Scenario& scenario,
                                             runtime::RuntimeConfig c) {
  // No plan dives into ground the camera has not seen: the floor is known from the altitude.
  const bool has_floor =
      std::any_of(scenario.world.primitives().begin(), scenario.world.primitives().end(),
                  [](const sim::Primitive& p) { return p.kind() == sim::PrimitiveKind::kFloor; });
  if (has_floor && !c.planner.grid.virtual_floor) c.planner.grid.virtual_floor = 0.0;
  if (scenario.task.ceiling && !c.planner.grid.virtual_ceiling)
    c.planner.grid.virtual_ceiling = scenario.task.ceiling;
  return c;
}

}  // namespace gpa::eval
