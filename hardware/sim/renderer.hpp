// CPU rendering of the simulator's world: the depth camera (metric depth along the
// optical axis, an optional sensor noise model) and the FPV camera (RGB: Lambert shading of the
// primitives' colours, a 1 m ground grid, a sky gradient and distance haze, so that a person can
// judge distance and fly by it). One ray per pixel through a ViewRays built per frame
// (World::raycast's hits, tiled by the image; each calling thread keeps its storage between
// frames); rows are split over worker threads, and every pixel depends only on the world, the
// pose and (for noise) a seed drawn per frame, so the output is the same with any number of
// threads. The authors render depth
// with CUDA point splatting and have no RGB camera; this needs neither.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "hardware/link/sensors.hpp"
#include "hardware/sim/world.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"

namespace gpa::sim {

// Depth sensor noise, after stereo depth cameras (a RealSense D435's RMS error grows with the
// square of the depth): z + N(0, (sigma_1m z^2)^2), plus dropouts (no return). All off by default.
struct DepthNoise {
  double sigma_1m = 0.0;    // m of noise at 1 m (0.005 is D435-like)
  double dropout = 0.0;     // fraction of pixels without return
  double max_range = 10.0;  // m; surfaces farther away give no return
  double min_range = 0.1;   // m; nearer surfaces give no return (the sensor's blind zone)
};

struct RenderConfig {
  int threads = 2;  // worker threads (1: render on the caller's thread)
};

// Depth along the optical axis for every pixel of `camera` on a body at `pose`; 0 = no return.
// `seed` drives the noise (ignored without noise).
geometry::DepthImage renderDepth(const World& world, const geometry::CameraModel& camera,
                                 const geometry::Pose& pose, const DepthNoise& noise = {},
                                 std::uint64_t seed = 0, const RenderConfig& config = {});

struct FpvStyle {
  Eigen::Vector3f sky_horizon{0.78f, 0.86f, 0.95f};
  Eigen::Vector3f sky_zenith{0.35f, 0.55f, 0.85f};
  Eigen::Vector3f light_direction{0.4f, 0.3f, 0.87f};  // towards the sun (normalised on use)
  float ambient = 0.35f;                               // light on faces turned away from the sun
  float grid_spacing = 1.0f;                           // m between the floor's grid lines
  float grid_line_width = 0.03f;                       // m
  float haze_distance = 60.0f;  // m at which the haze has taken half the colour
  double max_range = 200.0;     // m; beyond it, the sky
};

// The FPV image (8-bit RGB) of `camera` on a body at `pose`.
link::RgbImage renderFpv(const World& world, const geometry::CameraModel& camera,
                         const geometry::Pose& pose, const FpvStyle& style = {},
                         const RenderConfig& config = {});

}  // namespace gpa::sim
