// Our MAVLink codec (hardware/mavlink) as the peer of node-mavlink in the oracle test
// tests/oracle/mavlink/codec.mjs. It reads one JSON request a line on stdin and answers each with
// one JSON line on stdout:
//   {"op":"info"} -> {"messages":[{"id","name","crc_extra","min_length","max_length"}, ...]}
//   {"op":"encode","message":"HEARTBEAT","fields":{...},"seq","sysid","compid","version"[,
//    "passphrase","link_id","unix_ms"]} -> {"hex":"..."}: encodeFrame, or with a passphrase a
//    Signer (key = SHA-256 of the passphrase) at the time given
//   {"op":"decode","hex":"..."[,"passphrase"]} -> {"frames":[{"version","seq","sysid","compid",
//    "msgid","message","fields","signed"[,"link_id","timestamp"][,"signature"]}],
//    "counters":{...}}: a StreamParser, decodePayload and, with a passphrase, a SignatureVerifier
//    that requires signing and keeps its streams' timestamps from request to request ("signature":
//    "" or why refused)
//   anything that fails -> {"error":"..."}
// The fields are the structs' members by name (messages.hpp), written out by nlohmann-json
// independently of the codec's own definitions.
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "hardware/mavlink/codec.hpp"
#include "hardware/mavlink/messages.hpp"
#include "hardware/mavlink/signing.hpp"
#include "hardware/mavlink/stream_parser.hpp"
#include "tests/common/hex.hpp"

namespace gpa::mavlink {
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Heartbeat, type, autopilot, base_mode, custom_mode,
                                   system_status, mavlink_version)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SysStatus, onboard_control_sensors_present,
                                   onboard_control_sensors_enabled, onboard_control_sensors_health,
                                   load, voltage_battery, current_battery, battery_remaining,
                                   drop_rate_comm, errors_comm, errors_count1, errors_count2,
                                   errors_count3, errors_count4,
                                   onboard_control_sensors_present_extended,
                                   onboard_control_sensors_enabled_extended,
                                   onboard_control_sensors_health_extended)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(StatusText, severity, text, id, chunk_seq)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CommandLong, target_system, target_component, command,
                                   confirmation, param1, param2, param3, param4, param5, param6,
                                   param7)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(CommandAck, command, result, progress, result_param2,
                                   target_system, target_component)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(SetPositionTargetLocalNed, time_boot_ms, target_system,
                                   target_component, coordinate_frame, type_mask, x, y, z, vx, vy,
                                   vz, afx, afy, afz, yaw, yaw_rate)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(PositionTargetLocalNed, time_boot_ms, coordinate_frame,
                                   type_mask, x, y, z, vx, vy, vz, afx, afy, afz, yaw, yaw_rate)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(LocalPositionNed, time_boot_ms, x, y, z, vx, vy, vz)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(AttitudeQuaternion, time_boot_ms, q1, q2, q3, q4, rollspeed,
                                   pitchspeed, yawspeed, repr_offset_q)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Odometry, time_usec, frame_id, child_frame_id, x, y, z, q, vx,
                                   vy, vz, rollspeed, pitchspeed, yawspeed, pose_covariance,
                                   velocity_covariance, reset_counter, estimator_type, quality)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(RcChannels, time_boot_ms, chancount, chan, rssi)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(ExtendedSysState, vtol_state, landed_state)
}  // namespace gpa::mavlink

namespace {

using namespace gpa::mavlink;
using nlohmann::json;

// The message named `name` from its fields: every member present, no other key.
template <class... T>
Message messageFromJson(std::type_identity<std::variant<T...>>, const std::string& name,
                        const json& fields) {
  std::optional<Message> message;
  const auto parse = [&](auto type) {
    using M = typename decltype(type)::type;
    if (name != M::kName) return false;
    const M m = fields.get<M>();
    for (const auto& [key, value] : fields.items()) {
      if (!json(m).contains(key)) throw std::invalid_argument(name + ": unknown field " + key);
    }
    message = m;
    return true;
  };
  if (!(parse(std::type_identity<T>{}) || ...))
    throw std::invalid_argument("unknown message " + name);
  return *message;
}

using gpa::test::toHex;

std::vector<std::uint8_t> fromHex(const std::string& hex) {
  if (hex.size() % 2) throw std::invalid_argument("hex: odd number of digits");
  std::vector<std::uint8_t> out;
  for (std::size_t i = 0; i < hex.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  return out;
}

class Peer {
 public:
  json answer(const json& request) {
    const std::string op = request.at("op").get<std::string>();
    if (op == "info") return info(std::type_identity<Message>{});
    if (op == "encode") return encode(request);
    if (op == "decode") return decode(request);
    throw std::invalid_argument("unknown op " + op);
  }

 private:
  std::map<std::string, SignatureVerifier> verifiers_;

  // What messageInfo() tells of each message type.
  template <class... T>
  static json info(std::type_identity<std::variant<T...>> = {}) {
    json messages = json::array();
    for (const MessageInfo* m : {messageInfo(T::kId)...}) {
      messages.push_back({{"id", m->id},
                          {"name", m->name},
                          {"crc_extra", m->crc_extra},
                          {"min_length", m->min_length},
                          {"max_length", m->max_length}});
    }
    return {{"messages", messages}};
  }

  static json encode(const json& r) {
    const Message message = messageFromJson(std::type_identity<Message>{},
                                            r.at("message").get<std::string>(), r.at("fields"));
    const FrameHeader header{.seq = r.at("seq").get<std::uint8_t>(),
                             .sysid = r.at("sysid").get<std::uint8_t>(),
                             .compid = r.at("compid").get<std::uint8_t>(),
                             .version = r.at("version").get<int>()};
    if (!r.contains("passphrase")) return {{"hex", toHex(encodeFrame(message, header))}};
    Signer signer(keyFromPassphrase(r.at("passphrase").get<std::string>()),
                  r.at("link_id").get<std::uint8_t>());
    const auto unix_ns = r.at("unix_ms").get<std::uint64_t>() * 1'000'000ull;
    return {{"hex", toHex(signer.encode(message, header, unix_ns))}};
  }

  json decode(const json& r) {
    StreamParser parser;
    parser.feed(fromHex(r.at("hex").get<std::string>()));
    SignatureVerifier* verifier = nullptr;
    if (r.contains("passphrase")) {
      const auto passphrase = r.at("passphrase").get<std::string>();
      verifier =
          &verifiers_.try_emplace(passphrase, keyFromPassphrase(passphrase), true).first->second;
    }
    json frames = json::array();
    while (const auto f = parser.next()) {
      const Message m = decodePayload(f->msgid, f->payload);
      json frame = {{"version", f->version},   {"seq", f->seq},
                    {"sysid", f->sysid},       {"compid", f->compid},
                    {"msgid", f->msgid},       {"message", messageName(f->msgid)},
                    {"signed", f->is_signed()}};
      frame["fields"] = std::visit([](const auto& x) { return json(x); }, m);
      if (f->is_signed()) {
        frame["link_id"] = f->link_id;
        frame["timestamp"] = f->timestamp;
      }
      if (verifier) frame["signature"] = verifier->verify(*f);
      frames.push_back(frame);
    }
    const ParserCounters& c = parser.counters();
    return {{"frames", frames},
            {"counters",
             {{"frames", c.frames},
              {"bad_checksum", c.bad_checksum},
              {"unknown_message", c.unknown_message},
              {"bad_length", c.bad_length},
              {"bad_flags", c.bad_flags},
              {"bytes_skipped", c.bytes_skipped}}}};
  }
};

}  // namespace

int main() {
  Peer peer;
  std::string line;
  while (std::getline(std::cin, line)) {
    json out;
    try {
      out = peer.answer(json::parse(line));
    } catch (const std::exception& e) {
      out = {{"error", e.what()}};
    }
    std::cout << out.dump() << std::endl;
  }
  return 0;
}
