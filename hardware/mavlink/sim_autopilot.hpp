// The embedded simulator as a MAVLink 2 autopilot (hardware/README.md, MAVLink): the quadrotor
// of sim::SimVehicle served over a Transport in real time, behaving as PX4 (or ArduPilot Copter)
// does where the link's behaviour depends on it:
//   - starts disarmed, idle on its stand at the start pose (the physics still), in POSCTL
//     (ArduPilot: LOITER); arms and disarms only on MAV_CMD_COMPONENT_ARM_DISARM (disarming in the
//     air is denied unless forced with 21196, as PX4 does) and disarms itself 2 s after landing;
//   - OFFBOARD (MAV_CMD_DO_SET_MODE, custom main mode 6) is refused (TEMPORARILY_REJECTED, with a
//     STATUSTEXT) unless SET_POSITION_TARGET_LOCAL_NED has been arriving at 2 Hz or more; in
//     OFFBOARD it tracks them (position, velocity, acceleration, yaw as the type_mask says), and
//     when they stop for offboard_loss_s (PX4's COM_OF_LOSS_T) it falls back to AUTO.LOITER and
//     says so (ArduPilot GUIDED: holds where it is, staying in GUIDED);
//   - AUTO.LOITER holds the position where it was entered, MAV_CMD_NAV_LAND (or AUTO.LAND)
//     descends at 0.7 m/s to the floor;
//   - every COMMAND_LONG is answered with a COMMAND_ACK (UNSUPPORTED for commands it does not
//     know);
//   - it sends HEARTBEAT and SYS_STATUS (a slowly draining battery) at 1 Hz, EXTENDED_SYS_STATE at
//     1 Hz, LOCAL_POSITION_NED and ATTITUDE_QUATERNION at telemetry_rate, the tracked setpoint as
//     POSITION_TARGET_LOCAL_NED at 10 Hz;
//   - the link can be told to drop, delay or corrupt frames (both ways, seeded) or be cut, and a
//     "safety pilot" can take over (switch to POSCTL) at any moment.
// Its NED origin lies where FrameConvention says in the scenario's world, so what it reports is the
// simulated world's ground truth seen through the flight controller's frames.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "hardware/mavlink/frames.hpp"
#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/mavlink/signing.hpp"
#include "hardware/mavlink/stream_parser.hpp"
#include "hardware/mavlink/transport.hpp"
#include "hardware/sim/sim_vehicle.hpp"

namespace gpa::mavlink {

// What the simulated radio link does to frames, both ways: each frame dropped with probability
// `drop`, held back `delay_s`, one random byte flipped with probability `corrupt`; `cut`: nothing
// passes.
struct LinkFaults {
  double drop = 0.0;
  double delay_s = 0.0;
  double corrupt = 0.0;
  bool cut = false;
};
std::string validate(const LinkFaults& faults);

struct SimAutopilotConfig {
  FrameConvention frames;
  Autopilot personality = Autopilot::kPx4;  // kPx4 or kArduPilot
  std::uint8_t system_id = 1, component_id = 1;
  double telemetry_rate = 50.0;  // Hz of LOCAL_POSITION_NED and ATTITUDE_QUATERNION
  double offboard_loss_s = 1.0;  // COM_OF_LOSS_T
  double floor_z = 0.0;          // world z of the ground a landing stops at
  LinkFaults faults;
  std::uint32_t seed = 1;                 // the faults' randomness
  std::optional<SigningKey> signing_key;  // sign what it sends, verify what it receives
  bool require_signing = false;
};
std::string validate(const SimAutopilotConfig& config);

struct SimAutopilotStatus {
  bool armed = false;
  std::string mode;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  std::uint64_t setpoints_received = 0, commands_received = 0, frames_in = 0, frames_out = 0,
                frames_dropped = 0, frames_corrupted = 0, signature_refused = 0;
  ParserCounters parser;
  bool heard_companion = false;  // a HEARTBEAT from the companion arrived
  std::string transport;
};

class SimAutopilot {
 public:
  // Starts serving at once, disarmed at (start, yaw) in the world. Throws std::invalid_argument on
  // a bad config.
  SimAutopilot(const SimAutopilotConfig& config, std::unique_ptr<Transport> transport,
               const Eigen::Vector3d& start, double start_yaw);
  ~SimAutopilot();
  SimAutopilot(const SimAutopilot&) = delete;
  SimAutopilot& operator=(const SimAutopilot&) = delete;

  void setFaults(const LinkFaults& faults);  // any thread; std::invalid_argument if bad
  void takeOver();                           // the safety pilot switches to POSCTL (LOITER)
  SimAutopilotStatus status() const;
  std::uint16_t localPort() const { return local_port_; }

 private:
  enum class Mode { kPosctl, kOffboard, kLoiter, kLand };
  struct Delayed {
    double due = 0.0;
    std::vector<std::uint8_t> bytes;
  };
  void run();
  double now() const;
  void handle(const Frame& frame, double t);
  void handleCommand(const CommandLong& c, double t);
  void ack(const CommandLong& c, std::uint8_t result);
  void text(std::uint8_t severity, const std::string& message);
  void setMode(Mode mode, double t, const std::string& why = "");
  void fly(double t);
  void sendTelemetry(double t);
  void send(const Message& m);
  void deliver(double t);
  std::vector<std::uint8_t> afflict(std::vector<std::uint8_t> bytes);  // faults, or {} if dropped
  std::uint32_t customMode() const;
  std::string modeText() const;

  SimAutopilotConfig config_;
  std::unique_ptr<Transport> transport_;
  std::uint16_t local_port_ = 0;
  sim::SimVehicle vehicle_;
  StreamParser parser_;
  std::optional<Signer> signer_;
  std::optional<SignatureVerifier> verifier_;
  std::mt19937 rng_;
  std::uint8_t seq_ = 0;
  const std::chrono::steady_clock::time_point epoch_ = std::chrono::steady_clock::now();

  mutable std::mutex mutex_;  // everything below, and the vehicle
  LinkFaults faults_;
  bool take_over_ = false;
  bool armed_ = false, landed_ = true;
  Mode mode_ = Mode::kPosctl;
  double landed_at_ = -1.0;
  std::deque<double> setpoint_times_;
  std::optional<link::TrajectorySetpoint> offboard_;
  bool guided_hold_ = false;  // ArduPilot GUIDED without a fresh setpoint: holding
  link::TrajectorySetpoint hold_;
  double land_started_ = 0.0;
  Eigen::Vector3d land_from_ = Eigen::Vector3d::Zero();
  bool heard_companion_ = false;
  std::deque<Delayed> outbox_, inbox_;
  SimAutopilotStatus counters_;

  std::atomic<bool> quit_{false};
  std::thread thread_;
};

}  // namespace gpa::mavlink
