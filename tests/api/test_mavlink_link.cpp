// The MAVLink vehicle link end to end on loopback UDP, in real time: MavlinkVehicle (the companion
// side) against SimAutopilot (the simulator as a PX4- or ArduPilot-like autopilot). The companion
// heartbeats and streams setpoints from its first telemetry on, never arms by itself, arms and
// engages OFFBOARD only when asked, flies where it is told, notices when the safety pilot takes
// over and when the link is cut, and keeps working through dropped, delayed and corrupted frames;
// the autopilot refuses OFFBOARD without a setpoint stream and falls back to a hold when the
// stream stops; signing keeps strangers out.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <thread>

#include "hardware/mavlink/codec.hpp"
#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/mavlink/sim_autopilot.hpp"

namespace gpa::mavlink {
namespace {

using namespace std::chrono_literals;

const Eigen::Vector3d kStart(0.0, 0.0, 1.5);

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Polls `done` every 10 ms for at most `timeout`.
bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return done();
}

struct Link {
  std::unique_ptr<SimAutopilot> autopilot;
  std::unique_ptr<MavlinkVehicle> vehicle;
};

FrameConvention convention() {
  FrameConvention c;
  c.origin = {kStart.x(), kStart.y(), 0.0};
  return c;
}

Link connect(SimAutopilotConfig ap = {}, MavlinkVehicleConfig v = {}) {
  ap.frames = convention();
  v.frames = convention();
  Link link;
  link.autopilot =
      std::make_unique<SimAutopilot>(ap, openTransport("udpin://127.0.0.1:0"), kStart, 0.3);
  const std::string to = "udpout://127.0.0.1:" + std::to_string(link.autopilot->localPort());
  link.vehicle = std::make_unique<MavlinkVehicle>(v, openTransport(to), steadySeconds);
  return link;
}

bool hasEvent(const std::vector<FlightControllerEvent>& events, const std::string& kind,
              const std::string& part) {
  for (const auto& e : events)
    if (e.kind == kind && e.message.find(part) != std::string::npos) return true;
  return false;
}

TEST(MavlinkLink, HeartbeatsAndStreamsButNeverArmsByItself) {
  Link link = connect();
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  std::this_thread::sleep_for(1500ms);
  const FlightControllerStatus s = link.vehicle->status();
  EXPECT_TRUE(s.connected);
  EXPECT_EQ(s.autopilot, Autopilot::kPx4);
  EXPECT_EQ(s.mode, "POSCTL");
  EXPECT_FALSE(s.armed);
  EXPECT_FALSE(s.link_lost);
  EXPECT_FALSE(s.steering);
  EXPECT_GE(s.setpoint_rate_hz, 40.0);  // 50 Hz configured; a busy machine loses a few
  EXPECT_GT(s.battery_v, 15.0);
  const SimAutopilotStatus ap = link.autopilot->status();
  EXPECT_TRUE(ap.heard_companion);
  EXPECT_GE(ap.setpoints_received, 40u);
  EXPECT_EQ(ap.commands_received, 0u);  // nothing asked of it: not even an arm
  EXPECT_FALSE(ap.armed);
  // The state in the world frame: where the autopilot's vehicle stands, facing its start yaw.
  const link::VehicleState state = link.vehicle->state();
  EXPECT_LT((state.position - kStart).norm(), 1e-3);
  const Eigen::Vector3d forward = state.attitude * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(std::atan2(forward.y(), forward.x()), 0.3, 1e-3);
}

TEST(MavlinkLink, ArmsEngagesAndFliesWhereItIsTold) {
  Link link = connect();
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  std::this_thread::sleep_for(700ms);  // the stream runs for 0.5 s before OFFBOARD
  const CommandOutcome armed = link.vehicle->arm();
  EXPECT_TRUE(armed.accepted) << armed.message;
  const CommandOutcome engaged = link.vehicle->engage();
  EXPECT_TRUE(engaged.accepted) << engaged.message;
  ASSERT_TRUE(eventually([&] { return link.vehicle->steering(); }, 2s));
  EXPECT_EQ(link.vehicle->status().mode, "OFFBOARD");
  link::TrajectorySetpoint sp;
  sp.position = kStart + Eigen::Vector3d(1.0, 0.5, 0.3);
  sp.yaw = 0.3;
  const auto until = std::chrono::steady_clock::now() + 4s;
  while (std::chrono::steady_clock::now() < until) {  // the runtime's 100 Hz stream
    link.vehicle->command(sp);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_LT((link.vehicle->state().position - sp.position).norm(), 0.05);
  EXPECT_LT((link.autopilot->status().position - sp.position).norm(), 0.05);
  const auto events = link.vehicle->takeEvents();
  EXPECT_TRUE(hasEvent(events, "armed", "armed"));
  EXPECT_TRUE(hasEvent(events, "mode", "OFFBOARD: the planner steers"));
  // Disarming in the air is denied, as PX4 does; landing lands and disarms.
  const CommandOutcome disarm = link.vehicle->disarm();
  EXPECT_FALSE(disarm.accepted);
  EXPECT_EQ(disarm.result, mav::kResultDenied);
  EXPECT_TRUE(link.vehicle->land().accepted);
  EXPECT_TRUE(eventually([&] { return !link.vehicle->status().armed; }, 8s));
  EXPECT_LT(link.vehicle->state().position.z(), 0.1);
}

TEST(MavlinkLink, NoticesTheSafetyPilotTakingOver) {
  Link link = connect();
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  std::this_thread::sleep_for(700ms);
  ASSERT_TRUE(link.vehicle->arm().accepted);
  ASSERT_TRUE(link.vehicle->engage().accepted);
  ASSERT_TRUE(eventually([&] { return link.vehicle->steering(); }, 2s));
  link.vehicle->takeEvents();
  link.autopilot->takeOver();
  EXPECT_TRUE(eventually([&] { return !link.vehicle->steering(); }, 2s));
  EXPECT_EQ(link.vehicle->status().mode, "POSCTL");
  const auto events = link.vehicle->takeEvents();
  EXPECT_TRUE(hasEvent(events, "mode", "left OFFBOARD for POSCTL: the planner no longer steers"));
  EXPECT_TRUE(hasEvent(events, "text", "Safety pilot"));
}

TEST(MavlinkLink, ACutLinkIsLinkLostWithinHalfASecondAndComesBack) {
  Link link = connect();
  ASSERT_TRUE(eventually([&] { return !link.vehicle->status().link_lost; }, 3s));
  link.vehicle->takeEvents();
  LinkFaults cut;
  cut.cut = true;
  link.autopilot->setFaults(cut);
  const auto at = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually([&] { return link.vehicle->status().link_lost; }, 2s));
  const double told = std::chrono::duration<double>(std::chrono::steady_clock::now() - at).count();
  EXPECT_LT(told, 1.0);  // 0.5 s of silence, and the heartbeat's period of slack at most
  EXPECT_TRUE(hasEvent(link.vehicle->takeEvents(), "link", "LINK LOST"));
  const CommandOutcome arm = link.vehicle->arm();  // nobody answers
  EXPECT_FALSE(arm.accepted);
  EXPECT_EQ(arm.message, "arm: no COMMAND_ACK in 3 attempts");
  link.autopilot->setFaults({});
  EXPECT_TRUE(eventually([&] { return !link.vehicle->status().link_lost; }, 2s));
  EXPECT_TRUE(hasEvent(link.vehicle->takeEvents(), "link", "back"));
  EXPECT_FALSE(link.autopilot->status().armed);  // the lost arm command never arrived
}

TEST(MavlinkLink, OffboardIsRefusedWithoutASetpointStream) {
  SimAutopilotConfig config;
  config.frames = convention();
  SimAutopilot autopilot(config, openTransport("udpin://127.0.0.1:0"), kStart, 0.0);
  auto raw = openTransport("udpout://127.0.0.1:" + std::to_string(autopilot.localPort()));
  CommandLong c;
  c.target_system = 1;
  c.command = mav::kCmdDoSetMode;
  c.param1 = mav::kModeFlagCustomModeEnabled;
  c.param2 = 6;  // OFFBOARD
  ASSERT_TRUE(raw->send(encodeFrame(c, {0, 1, 191, 2})));
  StreamParser parser;
  std::optional<CommandAck> ack;
  bool told = false;
  const auto until = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < until && !(ack && told)) {
    parser.feed(raw->receive(20ms));
    while (std::optional<Frame> f = parser.next()) {
      const Message m = decodePayload(f->msgid, f->payload);
      if (const auto* a = std::get_if<CommandAck>(&m)) ack = *a;
      if (const auto* t = std::get_if<StatusText>(&m))
        told = told || t->text.find("Offboard is currently not possible") != std::string::npos;
    }
  }
  ASSERT_TRUE(ack.has_value());
  EXPECT_EQ(ack->command, mav::kCmdDoSetMode);
  EXPECT_EQ(ack->result, mav::kResultTemporarilyRejected);
  EXPECT_TRUE(told);
  EXPECT_EQ(autopilot.status().mode, "POSCTL");
}

TEST(MavlinkLink, WhenTheStreamStopsPx4FallsBackToAHold) {
  Link link = connect();
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  std::this_thread::sleep_for(700ms);
  ASSERT_TRUE(link.vehicle->arm().accepted);
  ASSERT_TRUE(link.vehicle->engage().accepted);
  ASSERT_TRUE(eventually([&] { return link.autopilot->status().mode == "OFFBOARD"; }, 2s));
  link.vehicle.reset();  // the companion computer dies: no more setpoints
  EXPECT_TRUE(eventually([&] { return link.autopilot->status().mode == "AUTO.LOITER"; }, 3s));
  EXPECT_TRUE(link.autopilot->status().armed);
}

TEST(MavlinkLink, ArduPilotGuidedWorksTheSameWay) {
  SimAutopilotConfig ap;
  ap.personality = Autopilot::kArduPilot;
  Link link = connect(ap);
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  ASSERT_TRUE(
      eventually([&] { return link.vehicle->status().autopilot == Autopilot::kArduPilot; }, 2s));
  std::this_thread::sleep_for(700ms);
  ASSERT_TRUE(link.vehicle->arm().accepted);
  const CommandOutcome guided = link.vehicle->engage();
  EXPECT_TRUE(guided.accepted) << guided.message;
  EXPECT_EQ(guided.message, "guided: accepted");
  ASSERT_TRUE(eventually([&] { return link.vehicle->steering(); }, 2s));
  EXPECT_EQ(link.vehicle->status().mode, "GUIDED");
  EXPECT_TRUE(link.vehicle->hold().accepted);
  EXPECT_TRUE(eventually([&] { return link.vehicle->status().mode == "LOITER"; }, 2s));
}

TEST(MavlinkLink, ThroughDroppedDelayedAndCorruptedFrames) {
  SimAutopilotConfig ap;
  ap.faults.drop = 0.1;
  ap.faults.delay_s = 0.05;
  ap.faults.corrupt = 0.02;
  ap.seed = 11;
  Link link = connect(ap);
  ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
  std::this_thread::sleep_for(700ms);
  // The command protocol resends: a lost COMMAND_LONG or COMMAND_ACK costs an attempt.
  ASSERT_TRUE(link.vehicle->arm().accepted);
  ASSERT_TRUE(link.vehicle->engage().accepted);
  link::TrajectorySetpoint sp;
  sp.position = kStart + Eigen::Vector3d(-0.5, 1.0, 0.0);
  sp.yaw = 0.3;
  const auto until = std::chrono::steady_clock::now() + 4s;
  while (std::chrono::steady_clock::now() < until) {
    link.vehicle->command(sp);
    std::this_thread::sleep_for(10ms);
  }
  EXPECT_LT((link.autopilot->status().position - sp.position).norm(), 0.05);
  const FlightControllerStatus s = link.vehicle->status();
  EXPECT_FALSE(s.link_lost);
  EXPECT_GT(s.parser.bad_checksum, 0u);  // the corrupted ones were caught, not flown on
  const SimAutopilotStatus a = link.autopilot->status();
  EXPECT_GT(a.frames_dropped, 0u);
  EXPECT_GT(a.frames_corrupted, 0u);
}

TEST(MavlinkLink, SigningKeepsUnsignedStrangersOut) {
  SimAutopilotConfig ap;
  ap.signing_key = keyFromPassphrase("gpa console test key");
  ap.require_signing = true;
  MavlinkVehicleConfig signed_config;
  signed_config.signing_key = ap.signing_key;
  signed_config.require_signing = true;
  {
    Link link = connect(ap, signed_config);
    ASSERT_TRUE(eventually([&] { return link.vehicle->hasTelemetry(); }, 3s));
    std::this_thread::sleep_for(700ms);
    EXPECT_TRUE(link.vehicle->arm().accepted);
    EXPECT_EQ(link.autopilot->status().signature_refused, 0u);
  }
  MavlinkVehicleConfig unsigned_config;
  unsigned_config.command_attempts = 2;
  unsigned_config.command_timeout_s = 0.3;
  Link stranger = connect(ap, unsigned_config);
  ASSERT_TRUE(eventually([&] { return stranger.vehicle->hasTelemetry(); }, 3s));
  const CommandOutcome arm = stranger.vehicle->arm();
  EXPECT_FALSE(arm.accepted);
  EXPECT_GT(stranger.autopilot->status().signature_refused, 0u);
  EXPECT_FALSE(stranger.autopilot->status().armed);
}

// A flight controller played frame by frame (our codec; the frames' conversions are the point):
// ODOMETRY in local NED with its velocity in body FRD lands in the world as computed by hand, and
// the radio's RC channel 3 becomes the throttle.
TEST(MavlinkLink, OdometryAndTheRadiosThrottleFromAHandPlayedAutopilot) {
  auto autopilot = openTransport("udpin://127.0.0.1:0");
  MavlinkVehicleConfig config;
  config.frames = convention();  // origin (0, 0, 0) in the world, north along world y (ENU)
  config.throttle_channel = 3;
  MavlinkVehicle vehicle(
      config, openTransport("udpout://127.0.0.1:" + std::to_string(autopilot->localPort())),
      steadySeconds);
  std::unique_ptr<link::ThrottleSource> throttle = vehicle.throttleSource();
  ASSERT_NE(throttle, nullptr);
  // Wait for the companion's first heartbeat: then the autopilot knows where to answer.
  StreamParser parser;
  bool heard = false;
  for (int i = 0; i < 200 && !heard; ++i) {
    parser.feed(autopilot->receive(10ms));
    while (std::optional<Frame> f = parser.next()) heard = heard || f->msgid == 0;
  }
  ASSERT_TRUE(heard);
  std::uint8_t seq = 0;
  auto send = [&](const Message& m) {
    ASSERT_TRUE(autopilot->send(encodeFrame(m, {seq++, 1, 1, 2})));
  };
  Heartbeat hb;
  hb.type = mav::kTypeQuadrotor;
  hb.autopilot = mav::kAutopilotPx4;
  hb.custom_mode = 3u << 16;
  send(hb);
  // Heading east (a quarter turn about down), 2 m north, 3 m east, 1.5 m up; flying forward (body
  // x) at 1 m/s and climbing (FRD z = -0.5); yawing right at 0.2 rad/s.
  Odometry o;
  o.frame_id = mav::kFrameLocalNed;
  o.child_frame_id = 12;  // MAV_FRAME_BODY_FRD
  o.x = 2, o.y = 3, o.z = -1.5;
  o.q = {static_cast<float>(std::cos(std::numbers::pi / 4)), 0, 0,
         static_cast<float>(std::sin(std::numbers::pi / 4))};
  o.vx = 1, o.vy = 0, o.vz = -0.5;
  o.yawspeed = 0.2f;
  send(o);
  RcChannels rc;
  rc.chancount = 8;
  rc.chan[2] = 1750;
  send(rc);
  ASSERT_TRUE(eventually([&] { return vehicle.hasTelemetry(); }, 2s));
  const link::VehicleState s = vehicle.state();
  // World (ENU): x east 3, y north 2, z up 1.5; forward is east = world x; velocity (1, 0, 0.5).
  EXPECT_LT((s.position - Eigen::Vector3d(3, 2, 1.5)).norm(), 1e-5);
  EXPECT_LT((s.velocity - Eigen::Vector3d(1, 0, 0.5)).norm(), 1e-5);
  EXPECT_LT((s.attitude * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitX()).norm(), 1e-5);
  EXPECT_LT((s.angular_velocity - Eigen::Vector3d(0, 0, -0.2)).norm(), 1e-6);  // right: -z in FLU
  std::optional<link::ThrottleSample> t;
  ASSERT_TRUE(eventually([&] { return (t = throttle->poll(0.0)).has_value(); }, 2s));
  EXPECT_NEAR(t->value, 0.75, 1e-9);              // 1750 us of 1000..2000
  EXPECT_FALSE(throttle->poll(0.0).has_value());  // nothing new since
  rc.chan[2] = 0xFFFF;                            // the channel unused (no signal): no throttle
  send(rc);
  std::this_thread::sleep_for(200ms);
  EXPECT_FALSE(throttle->poll(0.0).has_value());
}

}  // namespace
}  // namespace gpa::mavlink
