// gpa-server's vehicle (--vehicle; hardware/README.md, MAVLink): the simulated one, or a flight
// controller over MAVLink 2 (MavlinkVehicle) in the session's config, with its frames placed in
// the scenario's world and its geofence from the scenario's bounds; and the pilot's services that
// command it (arm, disarm, offboard or guided, hold, land).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::app {

struct VehicleOptions {
  std::string vehicle =
      "sim";  // sim, or mavlink:udpin://ADDR:PORT, udpout://..., serial://DEV:BAUD
  std::string signing_passphrase;  // MAVLink 2 signing: the key is its SHA-256 ...
  std::string signing_key;         // ... or 64 hex digits
  bool require_signing = false;    // refuse unsigned frames
  int rc_throttle_channel = 0;     // the radio's RC channel as the throttle; 0: the console's
  // Where the flight controller's NED origin lies in the scenario's world (default: the floor
  // under the scenario's start) and the world yaw of north (default 90 degrees: ENU).
  std::optional<Eigen::Vector3d> origin;
  double north_yaw_deg = 90.0;
};

// The geofence of a scenario: its world's bounds in x and y, 0.2 m above the floor up to its
// ceiling (or the bounds' top).
mavlink::Geofence scenarioGeofence(const sim::Scenario& scenario);

// Opens the flight controller's link (none for "sim") into session.flight_controller. Throws
// std::invalid_argument naming the option ("--vehicle: expected sim or mavlink:URI, got 'px4'",
// "--vehicle: mavlink:udpin://127.0.0.1:99999: port '99999' is not a number in 0..65535").
void configureVehicle(const VehicleOptions& options, const sim::Scenario& scenario,
                      session::SessionConfig& session);

}  // namespace gpa::app
