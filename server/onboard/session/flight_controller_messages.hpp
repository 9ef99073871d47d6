// The /vehicle/flight_controller channel's message (gpa.FlightController, JSON): a MAVLink flight
// controller's link, mode and health as MavlinkVehicle reports them (hardware/mavlink); also the
// status service's "vehicle" entry.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::session {

ChannelSchema flightControllerSchema();
// t: the flight's clock (s); steering: whether the planner steers now.
nlohmann::json flightControllerValue(const mavlink::FlightControllerStatus& s);
std::string flightControllerJson(double t, const mavlink::FlightControllerStatus& s);

}  // namespace gpa::session
