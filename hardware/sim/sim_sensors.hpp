// The simulated depth and FPV cameras behind link::DepthCamera and link::FpvCamera: frames are
// rendered from the world at the vehicle's true pose on a fixed schedule of the simulation clock
// (30 Hz by default), each stamped with its capture time. The depth noise is seeded per frame
// (seed, frame number), so a run is the same every time.
#pragma once

#include <cstdint>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "hardware/sim/renderer.hpp"
#include "hardware/sim/world.hpp"

namespace gpa::sim {

struct SimCameraConfig {
  double rate = 30.0;       // Hz
  double start_time = 0.0;  // s, time of the first frame
  RenderConfig render;
};

class SimDepthCamera final : public link::DepthCamera {
 public:
  SimDepthCamera(const World& world, const link::Vehicle& vehicle,
                 const geometry::CameraModel& camera, const DepthNoise& noise = {},
                 std::uint64_t seed = 0, const SimCameraConfig& config = {});
  const geometry::CameraModel& model() const override { return camera_; }
  // The frame due at `now`, if one is (frames that fell due between polls are skipped: the newest
  // one wins, as with a real camera driver).
  std::optional<link::DepthFrame> poll(double now) override;
  long frames() const { return frames_; }
  // Render threads from the next frame on (the image does not depend on them).
  void setRenderThreads(int threads) { config_.render.threads = threads; }

 private:
  const World& world_;
  const link::Vehicle& vehicle_;
  geometry::CameraModel camera_;
  DepthNoise noise_;
  std::uint64_t seed_;
  SimCameraConfig config_;
  double next_;
  long frames_ = 0;
};

class SimFpvCamera final : public link::FpvCamera {
 public:
  SimFpvCamera(const World& world, const link::Vehicle& vehicle,
               const geometry::CameraModel& camera, const FpvStyle& style = {},
               const SimCameraConfig& config = {});
  const geometry::CameraModel& model() const override { return camera_; }
  std::optional<link::FpvFrame> poll(double now) override;

 private:
  const World& world_;
  const link::Vehicle& vehicle_;
  geometry::CameraModel camera_;
  FpvStyle style_;
  SimCameraConfig config_;
  double next_;
};

}  // namespace gpa::sim
