#include "server/onboard/session/flight_controller_messages.hpp"

#include <nlohmann/json.hpp>

namespace gpa::session {

using json = nlohmann::json;

namespace {

const char* landedName(int state) {
  switch (state) {
    case mavlink::mav::kLandedStateOnGround:
      return "on ground";
    case mavlink::mav::kLandedStateInAir:
      return "in air";
    case mavlink::mav::kLandedStateTakeoff:
      return "taking off";
    case mavlink::mav::kLandedStateLanding:
      return "landing";
    default:
      return "unknown";
  }
}

json orNull(double v) { return v < 0.0 ? json(nullptr) : json(v); }

}  // namespace

ChannelSchema flightControllerSchema() {
  const json number = {{"type", {"number", "null"}}};
  const json integer = {{"type", "integer"}};
  json s = {{"title",
             "The MAVLink flight controller: link (ages in s, null: never), mode, arming, battery, "
             "status texts"},
            {"type", "object"},
            {"properties",
             {{"t", {{"type", "number"}}},
              {"transport", {{"type", "string"}}},
              {"connected", {{"type", "boolean"}}},
              {"autopilot", {{"type", "string"}}},
              {"system_id", integer},
              {"heartbeat_age_s", number},
              {"telemetry_age_s", number},
              {"link_lost", {{"type", "boolean"}}},
              {"armed", {{"type", "boolean"}}},
              {"mode", {{"type", "string"}}},
              {"our_mode", {{"type", "string"}}},
              {"in_our_mode", {{"type", "boolean"}}},
              {"steering", {{"type", "boolean"}}},
              {"landed", {{"type", "string"}}},
              {"battery_v", number},
              {"battery_percent", {{"type", {"integer", "null"}}}},
              {"setpoint_rate_hz", {{"type", "number"}}},
              {"setpoints_sent", integer},
              {"frames_in", integer},
              {"frames_out", integer},
              {"bad_checksum", integer},
              {"signature_refused", integer},
              {"fence_clamps", integer},
              {"texts",
               {{"type", "array"},
                {"items",
                 {{"type", "object"},
                  {"properties",
                   {{"t", {{"type", "number"}}},
                    {"severity", integer},
                    {"text", {{"type", "string"}}}}}}}}}}}};
  return {"gpa.FlightController", s.dump()};
}

json flightControllerValue(const mavlink::FlightControllerStatus& s) {
  json texts = json::array();
  for (const mavlink::FlightControllerText& t : s.texts)
    texts.push_back({{"t", t.t}, {"severity", t.severity}, {"text", t.text}});
  return {{"transport", s.transport},
          {"connected", s.connected},
          {"autopilot", mavlink::toString(s.autopilot)},
          {"system_id", s.target_system},
          {"heartbeat_age_s", orNull(s.heartbeat_age_s)},
          {"telemetry_age_s", orNull(s.telemetry_age_s)},
          {"link_lost", s.link_lost},
          {"armed", s.armed},
          {"mode", s.mode},
          {"our_mode", s.autopilot == mavlink::Autopilot::kArduPilot ? "GUIDED" : "OFFBOARD"},
          {"in_our_mode", s.in_our_mode},
          {"steering", s.steering},
          {"landed", landedName(s.landed_state)},
          {"battery_v", orNull(s.battery_v)},
          {"battery_percent", s.battery_percent < 0 ? json(nullptr) : json(s.battery_percent)},
          {"setpoint_rate_hz", s.setpoint_rate_hz},
          {"setpoints_sent", s.setpoints_sent},
          {"frames_in", s.frames_in},
          {"frames_out", s.frames_out},
          {"bad_checksum", s.parser.bad_checksum},
          {"signature_refused", s.signature_refused},
          {"fence_clamps", s.fence_clamps},
          {"texts", std::move(texts)}};
}

std::string flightControllerJson(double t, const mavlink::FlightControllerStatus& s) {
  json j = flightControllerValue(s);
  j["t"] = t;
  return j.dump();
}

}  // namespace gpa::session
