#include "hardware/sim/sim_sensors.hpp"

#include <cmath>
#include <stdexcept>

namespace gpa::sim {
namespace {

geometry::Pose poseOf(const link::Vehicle& vehicle) {
  const link::VehicleState s = vehicle.state();
  geometry::Pose p;
  p.position = s.position;
  p.orientation = s.attitude;
  return p;
}

void check(const SimCameraConfig& c, const geometry::CameraModel& camera) {
  if (!(std::isfinite(c.rate) && c.rate > 0.0))
    throw std::invalid_argument("camera rate: must be positive");
  if (const std::string e = geometry::validate(camera.intrinsics); !e.empty())
    throw std::invalid_argument("camera: " + e);
}

// Advances the schedule past `now`; true when a frame fell due.
bool due(double& next, double now, double rate) {
  if (now + 1e-9 < next) return false;
  const double period = 1.0 / rate;
  next += period * (std::floor((now + 1e-9 - next) / period) + 1.0);
  return true;
}

}  // namespace

SimDepthCamera::SimDepthCamera(const World& world, const link::Vehicle& vehicle,
                               const geometry::CameraModel& camera, const DepthNoise& noise,
                               std::uint64_t seed, const SimCameraConfig& config)
    : world_(world),
      vehicle_(vehicle),
      camera_(camera),
      noise_(noise),
      seed_(seed),
      config_(config),
      next_(config.start_time) {
  check(config, camera);
}

std::optional<link::DepthFrame> SimDepthCamera::poll(double now) {
  if (!due(next_, now, config_.rate)) return std::nullopt;
  link::DepthFrame f;
  f.t = now;
  f.pose = poseOf(vehicle_);
  f.image = renderDepth(world_, camera_, f.pose, noise_,
                        seed_ * 1000003ull + static_cast<std::uint64_t>(frames_), config_.render);
  ++frames_;
  return f;
}

SimFpvCamera::SimFpvCamera(const World& world, const link::Vehicle& vehicle,
                           const geometry::CameraModel& camera, const FpvStyle& style,
                           const SimCameraConfig& config)
    : world_(world),
      vehicle_(vehicle),
      camera_(camera),
      style_(style),
      config_(config),
      next_(config.start_time) {
  check(config, camera);
}

std::optional<link::FpvFrame> SimFpvCamera::poll(double now) {
  if (!due(next_, now, config_.rate)) return std::nullopt;
  link::FpvFrame f;
  f.t = now;
  f.pose = poseOf(vehicle_);
  f.image = renderFpv(world_, camera_, f.pose, style_, config_.render);
  return f;
}

}  // namespace gpa::sim
