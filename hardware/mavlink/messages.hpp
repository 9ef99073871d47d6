// The MAVLink 2 messages the flight-controller link speaks (common.xml and minimal.xml of the
// MAVLink definitions), as plain structs with SI-free wire units: each field is what the message
// definition says, in its units (m, m/s, rad, 1e-3 V, ...). Conversions to the project's frames
// live in frames.hpp; framing in codec.hpp.
//
// Each message type carries its id and its name (kId, kName); its definition, the fields in the
// order the XML lists them, base fields then extension fields, is in messages.cpp. The wire order
// (base fields sorted by type size, largest first, stable; extensions after, in XML order), the
// payload lengths and CRC_EXTRA are derived from that definition as the MAVLink serialisation
// spec does, never typed in as numbers.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>

namespace gpa::mavlink {

// MAV_TYPE, MAV_AUTOPILOT, MAV_MODE_FLAG, MAV_STATE, MAV_CMD, MAV_RESULT, MAV_FRAME, MAV_SEVERITY
// values used by the link (common.xml, minimal.xml).
namespace mav {
inline constexpr std::uint8_t kTypeQuadrotor = 2, kTypeGcs = 6, kTypeOnboardController = 18;
inline constexpr std::uint8_t kAutopilotGeneric = 0, kAutopilotArdupilotMega = 3,
                              kAutopilotInvalid = 8, kAutopilotPx4 = 12;
inline constexpr std::uint8_t kModeFlagCustomModeEnabled = 1, kModeFlagSafetyArmed = 128;
inline constexpr std::uint8_t kStateStandby = 3, kStateActive = 4, kStateCritical = 5;
inline constexpr std::uint16_t kCmdNavLand = 21, kCmdDoSetMode = 176, kCmdComponentArmDisarm = 400,
                               kCmdRequestMessage = 512;
inline constexpr std::uint8_t kResultAccepted = 0, kResultTemporarilyRejected = 1,
                              kResultDenied = 2, kResultUnsupported = 3, kResultFailed = 4,
                              kResultInProgress = 5;
inline constexpr std::uint8_t kFrameLocalNed = 1;
inline constexpr std::uint8_t kSeverityEmergency = 0, kSeverityCritical = 2, kSeverityError = 3,
                              kSeverityWarning = 4, kSeverityNotice = 5, kSeverityInfo = 6;
inline constexpr std::uint8_t kLandedStateUndefined = 0, kLandedStateOnGround = 1,
                              kLandedStateInAir = 2, kLandedStateTakeoff = 3,
                              kLandedStateLanding = 4;
}  // namespace mav

// #0, minimal.xml.
struct Heartbeat {
  static constexpr std::uint32_t kId = 0;
  static constexpr const char* kName = "HEARTBEAT";
  std::uint8_t type = 0;
  std::uint8_t autopilot = 0;
  std::uint8_t base_mode = 0;
  std::uint32_t custom_mode = 0;
  std::uint8_t system_status = 0;
  std::uint8_t mavlink_version = 3;
  bool operator==(const Heartbeat&) const = default;
};
// #1.
struct SysStatus {
  static constexpr std::uint32_t kId = 1;
  static constexpr const char* kName = "SYS_STATUS";
  std::uint32_t onboard_control_sensors_present = 0;
  std::uint32_t onboard_control_sensors_enabled = 0;
  std::uint32_t onboard_control_sensors_health = 0;
  std::uint16_t load = 0;              // 0.1 %
  std::uint16_t voltage_battery = 0;   // mV, UINT16_MAX: unknown
  std::int16_t current_battery = -1;   // 10 mA, -1: unknown
  std::int8_t battery_remaining = -1;  // %, -1: unknown
  std::uint16_t drop_rate_comm = 0, errors_comm = 0, errors_count1 = 0, errors_count2 = 0,
                errors_count3 = 0, errors_count4 = 0;
  // extensions
  std::uint32_t onboard_control_sensors_present_extended = 0;
  std::uint32_t onboard_control_sensors_enabled_extended = 0;
  std::uint32_t onboard_control_sensors_health_extended = 0;
  bool operator==(const SysStatus&) const = default;
};
// #253: text is up to 50 characters (NUL-padded on the wire, not NUL-terminated when full).
struct StatusText {
  static constexpr std::uint32_t kId = 253;
  static constexpr const char* kName = "STATUSTEXT";
  std::uint8_t severity = mav::kSeverityInfo;
  std::string text;
  // extensions
  std::uint16_t id = 0;
  std::uint8_t chunk_seq = 0;
  bool operator==(const StatusText&) const = default;
};
// #76.
struct CommandLong {
  static constexpr std::uint32_t kId = 76;
  static constexpr const char* kName = "COMMAND_LONG";
  std::uint8_t target_system = 0, target_component = 0;
  std::uint16_t command = 0;
  std::uint8_t confirmation = 0;
  float param1 = 0, param2 = 0, param3 = 0, param4 = 0, param5 = 0, param6 = 0, param7 = 0;
  bool operator==(const CommandLong&) const = default;
};
// #77.
struct CommandAck {
  static constexpr std::uint32_t kId = 77;
  static constexpr const char* kName = "COMMAND_ACK";
  std::uint16_t command = 0;
  std::uint8_t result = 0;
  // extensions
  std::uint8_t progress = 0;
  std::int32_t result_param2 = 0;
  std::uint8_t target_system = 0, target_component = 0;
  bool operator==(const CommandAck&) const = default;
};
// #84; type_mask bits: frames.hpp.
struct SetPositionTargetLocalNed {
  static constexpr std::uint32_t kId = 84;
  static constexpr const char* kName = "SET_POSITION_TARGET_LOCAL_NED";
  std::uint32_t time_boot_ms = 0;
  std::uint8_t target_system = 0, target_component = 0;
  std::uint8_t coordinate_frame = mav::kFrameLocalNed;
  std::uint16_t type_mask = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, afx = 0, afy = 0, afz = 0;
  float yaw = 0, yaw_rate = 0;
  bool operator==(const SetPositionTargetLocalNed&) const = default;
};
// #85: the autopilot's echo of the setpoint it tracks.
struct PositionTargetLocalNed {
  static constexpr std::uint32_t kId = 85;
  static constexpr const char* kName = "POSITION_TARGET_LOCAL_NED";
  std::uint32_t time_boot_ms = 0;
  std::uint8_t coordinate_frame = mav::kFrameLocalNed;
  std::uint16_t type_mask = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0, afx = 0, afy = 0, afz = 0;
  float yaw = 0, yaw_rate = 0;
  bool operator==(const PositionTargetLocalNed&) const = default;
};
// #32.
struct LocalPositionNed {
  static constexpr std::uint32_t kId = 32;
  static constexpr const char* kName = "LOCAL_POSITION_NED";
  std::uint32_t time_boot_ms = 0;
  float x = 0, y = 0, z = 0, vx = 0, vy = 0, vz = 0;
  bool operator==(const LocalPositionNed&) const = default;
};
// #31: q = (w, x, y, z), body FRD -> local NED.
struct AttitudeQuaternion {
  static constexpr std::uint32_t kId = 31;
  static constexpr const char* kName = "ATTITUDE_QUATERNION";
  std::uint32_t time_boot_ms = 0;
  float q1 = 1, q2 = 0, q3 = 0, q4 = 0;
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;  // rad/s, body FRD
  // extensions
  std::array<float, 4> repr_offset_q{};
  bool operator==(const AttitudeQuaternion&) const = default;
};
// #331 (frame_id MAV_FRAME_LOCAL_NED = 1, child_frame_id MAV_FRAME_BODY_FRD = 12 as PX4 sends).
struct Odometry {
  static constexpr std::uint32_t kId = 331;
  static constexpr const char* kName = "ODOMETRY";
  std::uint64_t time_usec = 0;
  std::uint8_t frame_id = 0, child_frame_id = 0;
  float x = 0, y = 0, z = 0;
  std::array<float, 4> q{1, 0, 0, 0};
  float vx = 0, vy = 0, vz = 0;  // in child_frame_id
  float rollspeed = 0, pitchspeed = 0, yawspeed = 0;
  std::array<float, 21> pose_covariance{}, velocity_covariance{};
  // extensions
  std::uint8_t reset_counter = 0;
  std::uint8_t estimator_type = 0;
  std::int8_t quality = 0;
  bool operator==(const Odometry&) const = default;
};
// #65: raw PWM-like values, 1000..2000 typically, UINT16_MAX: unused.
struct RcChannels {
  static constexpr std::uint32_t kId = 65;
  static constexpr const char* kName = "RC_CHANNELS";
  std::uint32_t time_boot_ms = 0;
  std::uint8_t chancount = 0;
  std::array<std::uint16_t, 18> chan{};  // chan1_raw .. chan18_raw
  std::uint8_t rssi = 255;
  bool operator==(const RcChannels&) const = default;
};
// #245.
struct ExtendedSysState {
  static constexpr std::uint32_t kId = 245;
  static constexpr const char* kName = "EXTENDED_SYS_STATE";
  std::uint8_t vtol_state = 0;
  std::uint8_t landed_state = mav::kLandedStateUndefined;
  bool operator==(const ExtendedSysState&) const = default;
};

using Message = std::variant<Heartbeat, SysStatus, StatusText, CommandLong, CommandAck,
                             SetPositionTargetLocalNed, PositionTargetLocalNed, LocalPositionNed,
                             AttitudeQuaternion, Odometry, RcChannels, ExtendedSysState>;

// The message's id (#0 ...) and name ("HEARTBEAT" ...).
std::uint32_t messageId(const Message& m);
const char* messageName(std::uint32_t id);  // nullptr: not one of ours

// What the serialisation needs of a message id we know: its CRC_EXTRA and its payload's lengths
// (base fields only, and with extensions), derived from the definition.
struct MessageInfo {
  std::uint32_t id = 0;
  const char* name = "";
  std::uint8_t crc_extra = 0;
  std::uint8_t min_length = 0;  // base fields: the v1 payload length
  std::uint8_t max_length = 0;  // with extensions
};
// nullptr when the id is not one of ours.
const MessageInfo* messageInfo(std::uint32_t id);

}  // namespace gpa::mavlink
