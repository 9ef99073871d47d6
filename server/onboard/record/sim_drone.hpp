// The simulated drone as gpa-eval's trials and gpa-server's live sessions fly it: its two
// cameras, its depth camera's noise and the runtime config a scenario is flown with. One
// definition, so that a trial and a live flight of one scenario fly the same drone.
#pragma once

#include "hardware/sim/renderer.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/geometry/camera.hpp"
#include "server/onboard/runtime/runtime.hpp"

namespace gpa::eval {

// The cameras of the simulated drone. The depth camera: a D435-like stereo depth stream; in
// headless trials 320 x 240 at 10 Hz by default (TrialConfig::depth_rate) (a mode the D435 offers),
// which keeps a trial more than 5x faster than real time on one core; gpa-server flies the same
// depth stream, and its FPV camera renders 640 x 480 at 30 Hz. The FPV camera: its own intrinsics,
// 3 cm above and 2 cm left of the depth camera.
geometry::CameraModel defaultDepthCamera(int width = 320, int height = 240);
geometry::CameraModel defaultFpvCamera();

// D435-like depth noise (what the trials and gpa-server fly with).
sim::DepthNoise defaultDepthNoise();
// The runtime config a scenario is flown with: with a floor in the world, the map's virtual floor
// on it (the vehicle knows its altitude; the camera looks ahead, not down); the task's flight
// ceiling (a geofence) as the map's virtual ceiling. Settings already made in `base` stay.
runtime::RuntimeConfig scenarioRuntimeConfig(const sim::Scenario& scenario,
                                             runtime::RuntimeConfig base);

}  // namespace gpa::eval
