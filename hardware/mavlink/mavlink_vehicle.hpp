// The flight controller behind link::Vehicle (hardware/README.md, MAVLink): a PX4 (OFFBOARD) or
// ArduPilot Copter (GUIDED) autopilot over MAVLink 2, on a Transport (transport.hpp).
//
// One thread of its own reads the link and writes to it:
//   - in: HEARTBEAT (armed, mode, autopilot), LOCAL_POSITION_NED or ODOMETRY (position,
//     velocity), ATTITUDE_QUATERNION (attitude, body rates), SYS_STATUS (battery), STATUSTEXT,
//     EXTENDED_SYS_STATE (landed), RC_CHANNELS (the radio's throttle), COMMAND_ACK; converted to
//     the project's frames (frames.hpp) and stamped with the runtime's clock on arrival;
//   - out: our HEARTBEAT at heartbeat_rate (an onboard controller's), and
//     SET_POSITION_TARGET_LOCAL_NED at setpoint_rate: the runtime's newest setpoint, or, while the
//     runtime is quiet (no command() for hold_after_s: the flight not running, or suspended), a
//     hold: where the vehicle is while the controller is outside our mode (somebody else flies
//     it), frozen where it was when it entered our mode; so the stream PX4 needs before OFFBOARD
//     is there from the start and engaging never yanks the vehicle elsewhere. Every setpoint is
//     clamped into the geofence.
// The pilot's commands (arm, disarm, engage OFFBOARD or GUIDED, hold, land) are sent only when the
// pilot asks (never by this class on its own), with the MAVLink command protocol: COMMAND_LONG,
// resent with confirmation + 1 until a COMMAND_ACK arrives, IN_PROGRESS waited out.
// steering() is true while the controller is armed, in our mode and its telemetry is fresh; when it
// leaves our mode (the safety pilot took over on the radio, a failsafe) or its telemetry goes stale
// (link lost), an event says so and the caller stops the planner.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "hardware/mavlink/frames.hpp"
#include "hardware/mavlink/signing.hpp"
#include "hardware/mavlink/stream_parser.hpp"
#include "hardware/mavlink/transport.hpp"

namespace gpa::mavlink {

// A box in the world (m) every setpoint's position is clamped into; velocity and acceleration
// pointing out of the box are cut where the position was clamped.
struct Geofence {
  Eigen::Vector3d min = Eigen::Vector3d::Constant(-1e9);
  Eigen::Vector3d max = Eigen::Vector3d::Constant(1e9);
};
std::string validate(const Geofence& fence);
// The setpoint clamped into the fence; `clamped` says whether anything changed.
link::TrajectorySetpoint applyGeofence(const Geofence& fence, const link::TrajectorySetpoint& s,
                                       bool* clamped = nullptr);

struct MavlinkVehicleConfig {
  FrameConvention frames;
  std::optional<Geofence> fence;
  std::uint8_t system_id = 1;        // ours: a companion computer shares the vehicle's system id
  std::uint8_t component_id = 191;   // MAV_COMP_ID_ONBOARD_COMPUTER
  double setpoint_rate = 50.0;       // Hz
  double heartbeat_rate = 1.0;       // Hz
  double telemetry_timeout_s = 0.5;  // older telemetry: link lost
  double hold_after_s = 0.1;         // no command() for this long: stream a hold
  double command_timeout_s = 1.0;    // per attempt
  int command_attempts = 3;
  std::optional<SigningKey> signing_key;  // sign what we send, verify what we receive
  bool require_signing = false;           // refuse unsigned frames (needs signing_key)
  std::uint8_t signing_link_id = 0;
  int throttle_channel = 0;  // RC_CHANNELS channel (1..18) of the throttle; 0: none
  double throttle_pwm_min = 1000.0, throttle_pwm_max = 2000.0;  // -> 0..1
};
std::string validate(const MavlinkVehicleConfig& config);

enum class Autopilot { kUnknown, kPx4, kArduPilot, kGeneric };
const char* toString(Autopilot autopilot);  // "unknown", "PX4", "ArduPilot", "generic"
// The flight mode a HEARTBEAT's custom_mode means: PX4's main/sub modes ("OFFBOARD", "POSCTL",
// "AUTO.LOITER", ...) or ArduCopter's ("GUIDED", "LOITER", ...); "mode N" when unknown.
std::string modeName(Autopilot autopilot, std::uint32_t custom_mode);
// Whether custom_mode is the mode we steer in: PX4 OFFBOARD (main mode 6), ArduCopter GUIDED (4).
bool isSteeringMode(Autopilot autopilot, std::uint32_t custom_mode);

struct CommandOutcome {
  bool accepted = false;
  int result = -1;      // MAV_RESULT of the COMMAND_ACK; -1: none arrived
  std::string message;  // "accepted", "denied (MAV_RESULT 2)", "no COMMAND_ACK in 3 attempts"...
};

struct FlightControllerText {
  double t = 0.0;
  int severity = 6;
  std::string text;
};

struct FlightControllerStatus {
  std::string transport;   // Transport::describe()
  bool connected = false;  // a heartbeat from an autopilot within 3 heartbeat periods
  Autopilot autopilot = Autopilot::kUnknown;
  int target_system = 0, target_component = 0;
  double heartbeat_age_s = -1.0;  // -1: never
  double telemetry_age_s = -1.0;  // -1: never
  bool link_lost = true;          // no telemetry within telemetry_timeout_s
  bool armed = false;
  std::string mode;  // modeName(); "" before the first heartbeat
  bool in_our_mode = false;
  bool steering = false;          // armed, in our mode, telemetry fresh
  int landed_state = 0;           // MAV_LANDED_STATE
  double battery_v = -1.0;        // -1: unknown
  int battery_percent = -1;       // -1: unknown
  double setpoint_rate_hz = 0.0;  // setpoints sent over the last second
  std::uint64_t setpoints_sent = 0, frames_in = 0, frames_out = 0, signature_refused = 0,
                fence_clamps = 0;
  ParserCounters parser;
  std::vector<FlightControllerText> texts;  // the newest 20, oldest first
};

// Something the pilot must hear about: "mode" (left or entered our mode, another mode), "armed",
// "link" (lost, back), "text" (a STATUSTEXT of severity warning or worse), "command".
struct FlightControllerEvent {
  double t = 0.0;
  std::string kind;
  std::string message;
};

class MavlinkVehicle final : public link::Vehicle {
 public:
  using Clock = std::function<double()>;  // the runtime's clock, s
  // Starts the link's thread; throws std::invalid_argument on a bad config.
  MavlinkVehicle(const MavlinkVehicleConfig& config, std::unique_ptr<Transport> transport,
                 Clock clock);
  ~MavlinkVehicle() override;
  MavlinkVehicle(const MavlinkVehicle&) = delete;
  MavlinkVehicle& operator=(const MavlinkVehicle&) = delete;

  // The newest telemetry in the world frame (t: when it arrived); armed from the heartbeat.
  // Before any telemetry: at the NED origin, at rest, t = 0.
  link::VehicleState state() const override;
  // Throws std::invalid_argument naming a non-finite field (the last good setpoint stays).
  void command(const link::TrajectorySetpoint& setpoint) override;

  // The pilot's commands; each blocks until the COMMAND_ACK (or the attempts run out).
  CommandOutcome arm();
  CommandOutcome disarm();
  CommandOutcome engage();  // PX4: OFFBOARD; ArduPilot: GUIDED (needs the setpoint stream)
  CommandOutcome hold();    // PX4: AUTO.LOITER; ArduPilot: LOITER
  CommandOutcome land();    // MAV_CMD_NAV_LAND

  bool steering() const;
  bool hasTelemetry() const;
  FlightControllerStatus status() const;
  std::vector<FlightControllerEvent> takeEvents();
  // The radio's throttle (config.throttle_channel); null when none is configured.
  std::unique_ptr<link::ThrottleSource> throttleSource();
  std::uint16_t localPort() const { return local_port_; }

 private:
  friend class RcThrottleSource;
  double steadyNow() const;
  void run();
  void handle(const Frame& frame, double now);
  void sendMessage(const Message& m);
  void sendSetpoint(double now);
  void checkLink(double now);
  void pushEvent(double t, std::string kind, std::string message);
  CommandOutcome sendCommand(CommandLong command, const char* what);

  MavlinkVehicleConfig config_;
  std::unique_ptr<Transport> transport_;
  Clock clock_;
  std::uint16_t local_port_ = 0;
  StreamParser parser_;
  std::optional<Signer> signer_;
  std::optional<SignatureVerifier> verifier_;
  std::uint8_t seq_ = 0;

  mutable std::mutex mutex_;
  std::condition_variable ack_cv_;
  // Telemetry (under mutex_).
  link::VehicleState state_;
  bool has_position_ = false;
  double position_at_ = -1.0, heartbeat_at_ = -1.0;
  Autopilot autopilot_ = Autopilot::kUnknown;
  int target_system_ = 0, target_component_ = 0;
  bool armed_ = false;
  std::uint32_t custom_mode_ = 0;
  bool have_mode_ = false;
  bool link_lost_ = true, link_seen_ = false;
  int landed_state_ = 0;
  double battery_v_ = -1.0;
  int battery_percent_ = -1;
  std::deque<FlightControllerText> texts_;
  std::deque<FlightControllerEvent> events_;
  std::deque<double> setpoint_times_;
  std::uint64_t setpoints_sent_ = 0, frames_in_ = 0, frames_out_ = 0, signature_refused_ = 0,
                fence_clamps_ = 0;
  // The runtime's setpoint (under mutex_).
  std::optional<link::TrajectorySetpoint> setpoint_;
  double setpoint_at_ = -1.0;
  std::optional<link::TrajectorySetpoint> hold_;
  // The command in flight (under mutex_): one at a time.
  std::mutex command_mutex_;
  std::optional<CommandLong> outgoing_;
  bool outgoing_due_ = false;  // the I/O thread sends outgoing_ next
  std::optional<CommandAck> ack_;
  // The radio's throttle (under mutex_).
  std::optional<link::ThrottleSample> throttle_;

  const std::chrono::steady_clock::time_point epoch_ = std::chrono::steady_clock::now();
  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace gpa::mavlink
