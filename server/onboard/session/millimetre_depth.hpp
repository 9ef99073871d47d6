// The simulated depth camera in whole millimetres, as a D435's 16-bit z16 stream delivers it: a
// depth of 0 or beyond 65.535 m is no return (0), every other one rounded to the millimetre, so
// that a 16-bit PNG (server/files/map_files.cpp) keeps the very image the planner saw.
#pragma once

#include <memory>
#include <optional>

#include "hardware/link/sensors.hpp"
#include "hardware/sim/sim_sensors.hpp"

namespace gpa::session {

class MillimetreDepthCamera final : public link::DepthCamera {
 public:
  explicit MillimetreDepthCamera(std::unique_ptr<sim::SimDepthCamera> camera)
      : camera_(std::move(camera)) {}
  const geometry::CameraModel& model() const override { return camera_->model(); }
  std::optional<link::DepthFrame> poll(double now) override;

 private:
  std::unique_ptr<sim::SimDepthCamera> camera_;
};

}  // namespace gpa::session
