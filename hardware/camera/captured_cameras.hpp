// Real cameras behind the link's interfaces (link::DepthCamera, link::FpvCamera): each poll takes
// the newest frame of its CaptureStream that passed the health check, if a new one came, stamps it
// with its capture time on the caller's clock (now minus the frame's age on the steady clock) and
// gives it the vehicle's pose at that time (PoseHistory, recorded at every poll). Depth counts
// become metres (the rig's unit; 0 stays no return); colour becomes RGB (grey is spread to RGB).
// A stream that stalls, freezes, goes blank or delivers the wrong size gives no frames: for the
// runtime its camera is stale.
#pragma once

#include <optional>

#include "hardware/camera/capture_stream.hpp"
#include "hardware/camera/pose_history.hpp"
#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"

namespace gpa::camera {

class CapturedDepthCamera final : public link::DepthCamera {
 public:
  // All given must outlive the camera.
  CapturedDepthCamera(CaptureStream& stream, const geometry::CameraModel& model, double unit_m,
                      const link::Vehicle& vehicle);
  const geometry::CameraModel& model() const override { return model_; }
  std::optional<link::DepthFrame> poll(double now) override;

 private:
  CaptureStream& stream_;
  geometry::CameraModel model_;
  double unit_m_;
  const link::Vehicle& vehicle_;
  PoseHistory poses_;
};

class CapturedFpvCamera final : public link::FpvCamera {
 public:
  CapturedFpvCamera(CaptureStream& stream, const geometry::CameraModel& model,
                    const link::Vehicle& vehicle);
  const geometry::CameraModel& model() const override { return model_; }
  std::optional<link::FpvFrame> poll(double now) override;

 private:
  CaptureStream& stream_;
  geometry::CameraModel model_;
  const link::Vehicle& vehicle_;
  PoseHistory poses_;
};

// The conversions, on their own for the tests.
geometry::DepthImage depthFromCounts(const RawFrame& frame, double unit_m);
link::RgbImage rgbFromFrame(const RawFrame& frame);  // BGR or grey -> RGB

}  // namespace gpa::camera
