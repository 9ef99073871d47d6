// The flight controller's frames (local NED, body FRD) against the project's (world z up, body
// FLU), on cases computed by hand: where a point, a velocity, an attitude and a heading land, both
// ways; the setpoint message and its type_mask; the geofence; the mode names of PX4 and ArduPilot;
// the transport URIs, UDP in and out, and the serial line on a pseudo-terminal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "hardware/mavlink/frames.hpp"
#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/mavlink/transport.hpp"

namespace gpa::mavlink {
namespace {

constexpr double kPi = std::numbers::pi;

void expectNear(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-9) {
  EXPECT_LT((a - b).norm(), tol) << "got " << a.transpose() << ", expected " << b.transpose();
}

TEST(MavlinkFrames, EnuByDefaultNorthIsWorldYEastIsWorldX) {
  const FrameConvention enu;  // origin 0, north along world y
  // NED (1 north, 2 east, 3 down): world x = east, y = north, z = -down.
  expectNear(nedToWorldPoint(enu, {1, 2, 3}), {2, 1, -3});
  expectNear(worldToNedPoint(enu, {2, 1, -3}), {1, 2, 3});
  expectNear(nedToWorldVector(enu, {0.5, -1, 2}), {-1, 0.5, -2});
}

TEST(MavlinkFrames, AnOriginAndAnotherNorth) {
  FrameConvention c;
  c.origin = {10, -4, 0.5};
  c.north_yaw = 0.0;  // north along world x: east is world -y (z up, right-handed)
  expectNear(nedToWorldPoint(c, {1, 2, 3}), {11, -6, -2.5});
  expectNear(worldToNedPoint(c, {11, -6, -2.5}), {1, 2, 3});
  expectNear(nedToWorldVector(c, {1, 2, 3}), {1, -2, -3});  // vectors ignore the origin
  c.north_yaw = kPi / 4;  // north along (1, 1) / sqrt 2, east along (1, -1) / sqrt 2
  const double r = std::sqrt(0.5);
  expectNear(nedToWorldVector(c, {1, 0, 0}), {r, r, 0});
  expectNear(nedToWorldVector(c, {0, 1, 0}), {r, -r, 0});
}

TEST(MavlinkFrames, LevelAttitudesFacingNorthAndEast) {
  const FrameConvention enu;
  // Level, facing north: FRD = NED. In the world the body's forward is north (0, 1, 0), its left
  // is west (-1, 0, 0), its up is up: a quarter turn about z.
  const Eigen::Matrix3d r =
      nedFrdToWorldFlu(enu, Eigen::Quaterniond::Identity()).toRotationMatrix();
  expectNear(r.col(0), {0, 1, 0});
  expectNear(r.col(1), {-1, 0, 0});
  expectNear(r.col(2), {0, 0, 1});
  EXPECT_NEAR(worldYawToHeading(enu, kPi / 2), 0.0, 1e-12);
  // Heading east: a quarter turn about down; forward is world x, world yaw 0.
  const Eigen::Quaterniond east(Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ()));
  expectNear(nedFrdToWorldFlu(enu, east).toRotationMatrix().col(0), {1, 0, 0});
  EXPECT_NEAR(headingToWorldYaw(enu, kPi / 2), 0.0, 1e-12);
  EXPECT_NEAR(worldYawToHeading(enu, 0.0), kPi / 2, 1e-12);
  // Heading south-west (225 degrees): world yaw 90 - 225 = -135 degrees.
  EXPECT_NEAR(headingToWorldYaw(enu, 5 * kPi / 4), -3 * kPi / 4, 1e-12);
}

TEST(MavlinkFrames, NoseUpPitchFacingNorth) {
  const FrameConvention enu;
  // Nose up by 10 degrees: FRD's pitch is positive about its right (y) axis; forward in NED is
  // (cos 10, 0, -sin 10), in the world (0, cos 10, sin 10).
  const double p = 10.0 * kPi / 180.0;
  const Eigen::Quaterniond q_nf(Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond q_wb = nedFrdToWorldFlu(enu, q_nf);
  expectNear(q_wb.toRotationMatrix().col(0), {0, std::cos(p), std::sin(p)});
  // A body rate: pitching up at 0.2 rad/s is q = +0.2 in FRD, -0.2 about FLU's y (left).
  expectNear(frdToFlu({0.1, 0.2, 0.3}), {0.1, -0.2, -0.3});
  expectNear(frdToFlu(frdToFlu({0.1, 0.2, 0.3})), {0.1, 0.2, 0.3});
}

TEST(MavlinkFrames, AttitudesRoundTripBothWays) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  for (double north : {0.0, kPi / 2, -1.1, 2.5}) {
    FrameConvention c;
    c.north_yaw = north;
    for (int i = 0; i < 50; ++i) {
      const Eigen::Quaterniond q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
      EXPECT_LT(worldFluToNedFrd(c, nedFrdToWorldFlu(c, q)).angularDistance(q), 1e-9);
      EXPECT_LT(nedFrdToWorldFlu(c, worldFluToNedFrd(c, q)).angularDistance(q), 1e-9);
      // Any body vector lands on the same world vector through either chain.
      const Eigen::Vector3d v_flu(n(rng), n(rng), n(rng));
      const Eigen::Vector3d via_ned = nedToWorldVector(c, worldFluToNedFrd(c, q) * frdToFlu(v_flu));
      expectNear(q * v_flu, via_ned, 1e-9);
      const double yaw = std::atan2(n(rng), n(rng));
      EXPECT_NEAR(std::remainder(headingToWorldYaw(c, worldYawToHeading(c, yaw)) - yaw, 2 * kPi),
                  0.0, 1e-12);
    }
  }
}

TEST(MavlinkFrames, TheSetpointMessageInLocalNed) {
  const FrameConvention enu;
  link::TrajectorySetpoint s;
  s.position = {2, 1, 5};      // 2 m east, 1 m north, 5 m up
  s.velocity = {1, 0, 0};      // east
  s.acceleration = {0, 0, 1};  // up
  s.yaw = 0.0;                 // facing east
  s.yaw_rate = 0.5;            // turning left (towards north)
  const SetPositionTargetLocalNed m = toSetpointMessage(enu, s);
  EXPECT_EQ(m.coordinate_frame, mav::kFrameLocalNed);
  EXPECT_EQ(m.type_mask, 2048);  // position, velocity, acceleration and yaw; yaw rate ignored
  EXPECT_FLOAT_EQ(m.x, 1);       // 1 m north
  EXPECT_FLOAT_EQ(m.y, 2);       // 2 m east
  EXPECT_FLOAT_EQ(m.z, -5);
  EXPECT_NEAR(m.vx, 0, 1e-6);
  EXPECT_FLOAT_EQ(m.vy, 1);
  EXPECT_NEAR(m.vz, 0, 1e-6);
  EXPECT_NEAR(m.afx, 0, 1e-6);
  EXPECT_NEAR(m.afy, 0, 1e-6);
  EXPECT_FLOAT_EQ(m.afz, -1);
  EXPECT_FLOAT_EQ(m.yaw, static_cast<float>(kPi / 2));  // heading east
  EXPECT_FLOAT_EQ(m.yaw_rate, -0.5f);                   // towards north: heading decreasing
  const link::TrajectorySetpoint back = fromSetpointMessage(enu, m);
  expectNear(back.position, s.position, 1e-6);
  expectNear(back.velocity, s.velocity, 1e-6);
  expectNear(back.acceleration, s.acceleration, 1e-6);
  EXPECT_NEAR(back.yaw, 0.0, 1e-6);
  EXPECT_EQ(back.yaw_rate, 0.0);  // ignored by the mask
}

TEST(MavlinkFrames, TheGeofenceClampsPositionsAndWhatPushesOut) {
  Geofence fence;
  fence.min = {-5, -5, 0.3};
  fence.max = {5, 5, 3.0};
  EXPECT_EQ(validate(fence), "");
  link::TrajectorySetpoint s;
  s.position = {6, 0, 0.1};
  s.velocity = {1, 1, -0.5};
  s.acceleration = {-1, 0, 0.2};
  bool clamped = false;
  const link::TrajectorySetpoint out = applyGeofence(fence, s, &clamped);
  EXPECT_TRUE(clamped);
  expectNear(out.position, {5, 0, 0.3});
  expectNear(out.velocity, {0, 1, 0});         // x and z pushed out: cut; y is free
  expectNear(out.acceleration, {-1, 0, 0.2});  // these point back in: kept
  s.position = {1, 2, 1};
  const link::TrajectorySetpoint inside = applyGeofence(fence, s, &clamped);
  EXPECT_FALSE(clamped);
  expectNear(inside.velocity, s.velocity);
  fence.max.z() = 0.2;
  EXPECT_NE(validate(fence), "");
}

TEST(MavlinkModes, Px4AndArduPilotModeNames) {
  EXPECT_EQ(modeName(Autopilot::kPx4, 6u << 16), "OFFBOARD");
  EXPECT_EQ(modeName(Autopilot::kPx4, 3u << 16), "POSCTL");
  EXPECT_EQ(modeName(Autopilot::kPx4, (4u << 16) | (3u << 24)), "AUTO.LOITER");
  EXPECT_EQ(modeName(Autopilot::kPx4, (4u << 16) | (6u << 24)), "AUTO.LAND");
  EXPECT_EQ(modeName(Autopilot::kPx4, 99u << 16), "mode " + std::to_string(99u << 16));
  EXPECT_TRUE(isSteeringMode(Autopilot::kPx4, 6u << 16));
  EXPECT_FALSE(isSteeringMode(Autopilot::kPx4, 3u << 16));
  EXPECT_EQ(modeName(Autopilot::kArduPilot, 4), "GUIDED");
  EXPECT_EQ(modeName(Autopilot::kArduPilot, 5), "LOITER");
  EXPECT_TRUE(isSteeringMode(Autopilot::kArduPilot, 4));
  EXPECT_FALSE(isSteeringMode(Autopilot::kArduPilot, 6u << 16));
}

TEST(MavlinkTransport, UrisAndTheirFaults) {
  TransportUri u = parseTransportUri("udpin://127.0.0.1:14540");
  EXPECT_EQ(u.kind, TransportUri::Kind::kUdpIn);
  EXPECT_EQ(u.host, "127.0.0.1");
  EXPECT_EQ(u.port, 14540);
  u = parseTransportUri("udpout://[::1]:14550");
  EXPECT_EQ(u.kind, TransportUri::Kind::kUdpOut);
  EXPECT_EQ(u.host, "::1");
  u = parseTransportUri("serial:///dev/ttyACM0:921600");
  EXPECT_EQ(u.kind, TransportUri::Kind::kSerial);
  EXPECT_EQ(u.device, "/dev/ttyACM0");
  EXPECT_EQ(u.baud, 921600u);
  auto fault = [](const char* uri) {
    try {
      parseTransportUri(uri);
    } catch (const TransportError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(fault("udpin://127.0.0.1:99999"),
            "udpin://127.0.0.1:99999: port '99999' is not a number in 0..65535");
  EXPECT_EQ(fault("tcp://127.0.0.1:5760").substr(0, 36), "tcp://127.0.0.1:5760: expected udpin");
  EXPECT_EQ(fault("udpout://127.0.0.1:0"), "udpout://127.0.0.1:0: udpout needs a port");
  EXPECT_EQ(fault("serial:///dev/ttyACM0:fast"),
            "serial:///dev/ttyACM0:fast: baud rate 'fast' is not a number in 1200..12000000");
  EXPECT_EQ(fault("udpin://localhost"), "udpin://localhost: expected ADDR:PORT");
  try {
    openTransport("udpin://not-an-address:0");
    ADD_FAILURE() << "a host name was accepted";
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()),
              "udpin://not-an-address:0: 'not-an-address' is not an IP address");
  }
}

TEST(MavlinkTransport, UdpInAnswersWhoeverSpokeFirst) {
  auto server = openTransport("udpin://127.0.0.1:0");
  ASSERT_NE(server->localPort(), 0);
  EXPECT_FALSE(server->hasPeer());
  const std::uint8_t hello[] = {1, 2, 3};
  EXPECT_FALSE(server->send(hello));  // nobody to answer yet
  auto client = openTransport("udpout://127.0.0.1:" + std::to_string(server->localPort()));
  EXPECT_EQ(client->describe().rfind("udp 127.0.0.1:", 0), 0u) << client->describe();  // loopback
  EXPECT_TRUE(client->send(hello));
  std::vector<std::uint8_t> got;
  for (int i = 0; i < 50 && got.empty(); ++i) got = server->receive(std::chrono::milliseconds(20));
  EXPECT_EQ(got, std::vector<std::uint8_t>({1, 2, 3}));
  EXPECT_TRUE(server->hasPeer());
  const std::uint8_t answer[] = {9};
  EXPECT_TRUE(server->send(answer));
  got.clear();
  for (int i = 0; i < 50 && got.empty(); ++i) got = client->receive(std::chrono::milliseconds(20));
  EXPECT_EQ(got, std::vector<std::uint8_t>({9}));
  // Nothing more: receive returns empty after its timeout.
  EXPECT_TRUE(client->receive(std::chrono::milliseconds(10)).empty());
}

// The serial transport on a pseudo-terminal (no device is opened): bytes written at the other end
// arrive, bytes sent arrive there, and a device that does not exist is named.
TEST(MavlinkTransport, SerialOnAPseudoTerminal) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(::grantpt(master), 0);
  ASSERT_EQ(::unlockpt(master), 0);
  const std::string slave = ::ptsname(master);
  auto serial = openTransport("serial://" + slave + ":115200");
  EXPECT_EQ(serial->describe(), "serial " + slave + " 115200");
  EXPECT_TRUE(serial->hasPeer());
  const std::uint8_t in[] = {0xFD, 0x01, 0x02};
  ASSERT_EQ(::write(master, in, sizeof in), 3);
  std::vector<std::uint8_t> got;
  for (int i = 0; i < 50 && got.size() < 3; ++i) {
    const std::vector<std::uint8_t> more = serial->receive(std::chrono::milliseconds(20));
    got.insert(got.end(), more.begin(), more.end());
  }
  EXPECT_EQ(got, std::vector<std::uint8_t>({0xFD, 0x01, 0x02}));
  const std::uint8_t out[] = {7, 8};
  EXPECT_TRUE(serial->send(out));
  std::uint8_t back[2] = {0, 0};
  pollfd p{master, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  ASSERT_EQ(::read(master, back, sizeof back), 2);
  EXPECT_EQ(back[0], 7);
  EXPECT_EQ(back[1], 8);
  EXPECT_TRUE(serial->receive(std::chrono::milliseconds(10)).empty());
  serial.reset();
  ::close(master);
  try {
    openTransport("serial:///dev/gpa-no-such-device:57600");
    ADD_FAILURE() << "a missing device was opened";
  } catch (const TransportError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("serial:///dev/gpa-no-such-device:57600: cannot open "
                                          "/dev/gpa-no-such-device: ",
                                          0),
              0u)
        << e.what();
  }
}

}  // namespace
}  // namespace gpa::mavlink
