#include "server/onboard/app/flight_controller.hpp"

#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "hardware/mavlink/mavlink_vehicle.hpp"

namespace gpa::app {

mavlink::Geofence scenarioGeofence(const sim::Scenario& scenario) {
  const sim::Aabb& b = scenario.world.bounds();
  mavlink::Geofence fence;
  fence.min = {b.min.x(), b.min.y(), 0.2};
  fence.max = {b.max.x(), b.max.y(), scenario.task.ceiling.value_or(b.max.z())};
  if (fence.max.z() <= fence.min.z()) fence.max.z() = fence.min.z() + 1.0;
  return fence;
}

void configureVehicle(const VehicleOptions& options, const sim::Scenario& scenario,
                      session::SessionConfig& session) {
  if (options.vehicle == "sim") {
    if (options.rc_throttle_channel != 0)
      throw std::invalid_argument("--rc-throttle: needs a flight controller (--vehicle mavlink:)");
    return;
  }
  if (!options.vehicle.starts_with("mavlink:"))
    throw std::invalid_argument("--vehicle: expected sim or mavlink:URI, got '" + options.vehicle +
                                "'");
  mavlink::MavlinkVehicleConfig config;
  config.frames.origin = options.origin.value_or(
      Eigen::Vector3d(scenario.start.position.x(), scenario.start.position.y(), 0.0));
  config.frames.north_yaw = options.north_yaw_deg * std::numbers::pi / 180.0;
  config.fence = scenarioGeofence(scenario);
  config.throttle_channel = options.rc_throttle_channel;
  try {
    if (!options.signing_key.empty()) {
      config.signing_key = mavlink::keyFromHex(options.signing_key);
    } else if (!options.signing_passphrase.empty()) {
      config.signing_key = mavlink::keyFromPassphrase(options.signing_passphrase);
    }
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("--mavlink-signing-key: ") + e.what());
  }
  config.require_signing = options.require_signing;
  if (const std::string e = mavlink::validate(config); !e.empty())
    throw std::invalid_argument("--vehicle: " + e);
  std::unique_ptr<mavlink::Transport> transport;
  try {
    transport = mavlink::openTransport(options.vehicle.substr(8));
  } catch (const mavlink::TransportError& e) {
    throw std::invalid_argument(std::string("--vehicle: mavlink:") + e.what());
  }
  const auto epoch = std::chrono::steady_clock::now();
  session.flight_controller =
      std::make_shared<mavlink::MavlinkVehicle>(config, std::move(transport), [epoch] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch).count();
      });
  session.radio_throttle = options.rc_throttle_channel != 0;
}

}  // namespace gpa::app
