// The sensors and operator inputs as the runtime sees them (hardware/README.md, The link): the
// depth camera, the FPV camera, the gaze source, the throttle and (for the RC-only baseline) the
// sticks. Each is polled by the runtime with the current time and hands over what arrived since
// the last poll, stamped with its capture time (never the time it was read), so the runtime can
// judge staleness honestly. The simulator's cameras and operators implement them, and so do
// gpa-server's network inputs for the pilot's gaze, throttle and sticks (server/onboard/session).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "planner/intent/rc_intent.hpp"

namespace gpa::link {

struct DepthFrame {
  double t = 0.0;              // capture time, s
  geometry::DepthImage image;  // metric, along the optical axis, 0 = no return
  geometry::Pose pose;         // the body pose at capture (from the state estimate)
};

// An 8-bit RGB image, row-major, 3 bytes a pixel.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

struct FpvFrame {
  double t = 0.0;
  RgbImage image;
  geometry::Pose pose;
};

struct ThrottleSample {
  double t = 0.0;
  double value = 0.0;  // 0..1, one channel, like a car's accelerator
};

class DepthCamera {
 public:
  virtual ~DepthCamera() = default;
  virtual const geometry::CameraModel& model() const = 0;
  // The newest frame captured since the last poll, if any.
  virtual std::optional<DepthFrame> poll(double now) = 0;
};

class FpvCamera {
 public:
  virtual ~FpvCamera() = default;
  virtual const geometry::CameraModel& model() const = 0;
  virtual std::optional<FpvFrame> poll(double now) = 0;
};

class GazeSource {
 public:
  virtual ~GazeSource() = default;
  // Every gaze sample (FPV pixels) captured since the last poll, oldest first.
  virtual std::vector<intent::GazeSample> poll(double now) = 0;
};

class ThrottleSource {
 public:
  virtual ~ThrottleSource() = default;
  virtual std::optional<ThrottleSample> poll(double now) = 0;
};

// The radio's direction sticks: the RC-only baseline's intent (the paper's comparison). The
// newest deflection since the last poll, if any arrived.
class SticksSource {
 public:
  virtual ~SticksSource() = default;
  virtual std::optional<intent::RcSticks> poll(double now) = 0;
};

}  // namespace gpa::link
