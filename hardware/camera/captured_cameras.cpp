#include "hardware/camera/captured_cameras.hpp"

#include <algorithm>
#include <cstring>

namespace gpa::camera {
namespace {

geometry::Pose poseOf(const link::VehicleState& s) {
  geometry::Pose p;
  p.position = s.position;
  p.orientation = s.attitude;
  return p;
}

// The caller's time of a frame: now minus its age on the steady clock.
double captureTime(const RawFrame& f, double now) {
  const double age = static_cast<double>(steadyNowNs() - f.steady_ns) * 1e-9;
  return now - std::max(0.0, age);
}

}  // namespace

geometry::DepthImage depthFromCounts(const RawFrame& f, double unit_m) {
  geometry::DepthImage image(f.width, f.height);
  const std::size_t n = static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height);
  for (std::size_t i = 0; i < n && 2 * i + 1 < f.data.size(); ++i) {
    std::uint16_t counts;
    std::memcpy(&counts, f.data.data() + 2 * i, 2);
    image.depth[i] = static_cast<float>(counts * unit_m);
  }
  return image;
}

link::RgbImage rgbFromFrame(const RawFrame& f) {
  link::RgbImage out;
  out.width = f.width;
  out.height = f.height;
  const std::size_t n = static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height);
  out.rgb.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    if (f.channels == 3) {
      out.rgb[3 * i] = f.data[3 * i + 2];
      out.rgb[3 * i + 1] = f.data[3 * i + 1];
      out.rgb[3 * i + 2] = f.data[3 * i];
    } else {
      out.rgb[3 * i] = out.rgb[3 * i + 1] = out.rgb[3 * i + 2] = f.data[i];
    }
  }
  return out;
}

CapturedDepthCamera::CapturedDepthCamera(CaptureStream& stream, const geometry::CameraModel& model,
                                         double unit_m, const link::Vehicle& vehicle)
    : stream_(stream), model_(model), unit_m_(unit_m), vehicle_(vehicle) {}

std::optional<link::DepthFrame> CapturedDepthCamera::poll(double now) {
  poses_.add(now, poseOf(vehicle_.state()));
  std::optional<RawFrame> f = stream_.take();
  if (!f) return std::nullopt;
  link::DepthFrame out;
  out.t = captureTime(*f, now);
  out.image = depthFromCounts(*f, unit_m_);
  out.pose = *poses_.at(out.t);
  return out;
}

CapturedFpvCamera::CapturedFpvCamera(CaptureStream& stream, const geometry::CameraModel& model,
                                     const link::Vehicle& vehicle)
    : stream_(stream), model_(model), vehicle_(vehicle) {}

std::optional<link::FpvFrame> CapturedFpvCamera::poll(double now) {
  poses_.add(now, poseOf(vehicle_.state()));
  std::optional<RawFrame> f = stream_.take();
  if (!f) return std::nullopt;
  link::FpvFrame out;
  out.t = captureTime(*f, now);
  out.image = rgbFromFrame(*f);
  out.pose = *poses_.at(out.t);
  return out;
}

}  // namespace gpa::camera
