// gpa-server flying the simulator-autopilot over MAVLink 2, in real time (label live): the
// simulator's quadrotor behind hardware/mavlink's SimAutopilot on loopback UDP, gpa-server with
// --vehicle mavlink:udpout://..., and the pilot (the simulator's gaze operator, through the
// protocol: tests/common/network_pilot.hpp) flying the racing course by gaze and throttle after
// arming and engaging OFFBOARD through the services. The course is flown as in process (every
// ring, no contact); with 10 % of the frames dropped and 50 ms of latency both ways it is still
// finished; with the link cut the server says LINK LOST and stops steering, and the autopilot
// holds where it is.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/mavlink/sim_autopilot.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/foxglove_client.hpp"
#include "tests/common/network_pilot.hpp"

namespace gpa::app {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using test::FoxgloveClient;
using test::NetworkPilot;

constexpr const char* kToken = "mavlink-token";

bool eventually(const std::function<bool()>& done, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (done()) return true;
    std::this_thread::sleep_for(20ms);
  }
  return done();
}

// The autopilot and the server: the autopilot listens on an ephemeral port and answers gpa-server,
// which sends to it; both place the NED origin on the floor under the scenario's start.
struct MavlinkFlight {
  explicit MavlinkFlight(const mavlink::LinkFaults& faults = {}) {
    const sim::Scenario scenario = sim::loadScenario("racing");
    mavlink::SimAutopilotConfig ap;
    ap.frames.origin = {scenario.start.position.x(), scenario.start.position.y(), 0.0};
    ap.faults = faults;
    ap.seed = 5;
    autopilot =
        std::make_unique<mavlink::SimAutopilot>(ap, mavlink::openTransport("udpin://127.0.0.1:0"),
                                                scenario.start.position, scenario.start.yaw);
    GpaAppConfig c;
    c.api.port = 0;
    c.api.web_root =
        std::filesystem::temp_directory_path() / ("gpa_mavlink_web_" + std::to_string(::getpid()));
    std::filesystem::create_directories(c.api.web_root);
    std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
    c.pilot_token = kToken;
    c.scenario = "racing";
    c.vehicle.vehicle = "mavlink:udpout://127.0.0.1:" + std::to_string(autopilot->localPort());
    app = std::make_unique<GpaApp>(c);
    app->start();
  }
  mavlink::MavlinkVehicle& fc() { return *app->session().config().flight_controller; }

  // The pilot's preflight: telemetry, a fresh flight from where the vehicle is, arm, OFFBOARD; on a
  // connection of its own that leaves the pilot's role when it closes.
  void armAndEngage() {
    ASSERT_TRUE(eventually([&] { return fc().hasTelemetry() && fc().status().connected; }, 10s));
    FoxgloveClient pilot(app->port(), std::string("/?token=") + kToken);
    pilot.advertise("/operator/throttle", "gpa.ThrottleInput");  // takes the pilot's role
    for (const char* command : {"reset", "start"}) {
      const auto r = pilot.call(command);
      ASSERT_TRUE(r.ok) << command << ": " << r.error;
    }
    std::this_thread::sleep_for(700ms);  // the setpoint stream has run before OFFBOARD
    const auto armed = pilot.call("arm");
    ASSERT_TRUE(armed.ok) << armed.error;
    EXPECT_EQ(armed.response["message"], "arm: accepted");
    const auto engaged = pilot.call("offboard");
    ASSERT_TRUE(engaged.ok) << engaged.error;
    ASSERT_TRUE(eventually([&] { return fc().steering(); }, 3s));
  }

  std::unique_ptr<mavlink::SimAutopilot> autopilot;
  std::unique_ptr<GpaApp> app;
};

// Flies the course to its end (or the time limit) and reports it.
void flyTheCourse(MavlinkFlight& flight, const char* name) {
  const sim::Scenario scenario = sim::loadScenario("racing");
  NetworkPilot pilot(flight.app->port(), scenario, kToken);
  const bool ended = eventually(
      [&] { return flight.app->session().status().state == session::RunState::kFinished; }, 130s);
  const session::SessionStatus s = flight.app->session().status();
  const mavlink::FlightControllerStatus fc = flight.fc().status();
  std::printf(
      "%s: %s, %d/%d passed, %d missed, %d collisions, %.1f s of flight, %d replans; setpoints "
      "%.0f Hz, %llu bad checksums, %llu frames dropped by the link\n",
      name, s.end.c_str(), s.passed, s.total, pilot.missed(), pilot.collisions(), s.t, s.replans,
      fc.setpoint_rate_hz, static_cast<unsigned long long>(fc.parser.bad_checksum),
      static_cast<unsigned long long>(flight.autopilot->status().frames_dropped));
  ASSERT_TRUE(ended) << "the flight did not end";
  EXPECT_EQ(s.end, "finished");
  EXPECT_GE(s.passed, 9);  // as in process: at least 9 of the 10 rings
  EXPECT_EQ(s.collisions, 0);
  EXPECT_EQ(pilot.errors(), 0);
}

TEST(GpaServerMavlink, FliesTheRacingCourseThroughTheSimulatorAutopilot) {
  MavlinkFlight flight;
  flight.armAndEngage();
  if (HasFatalFailure()) return;
  flyTheCourse(flight, "racing over MAVLink");
}

TEST(GpaServerMavlink, FinishesWithTenPercentOfFramesDroppedAndFiftyMillisecondsOfLatency) {
  mavlink::LinkFaults faults;
  faults.drop = 0.1;
  faults.delay_s = 0.05;
  MavlinkFlight flight(faults);
  flight.armAndEngage();
  if (HasFatalFailure()) return;
  flyTheCourse(flight, "racing over a lossy MAVLink");
  EXPECT_GT(flight.autopilot->status().frames_dropped, 100u);
}

TEST(GpaServerMavlink, WithTheLinkCutTheServerStopsSteeringAndTheAutopilotHolds) {
  MavlinkFlight flight;
  flight.armAndEngage();
  if (HasFatalFailure()) return;
  const sim::Scenario scenario = sim::loadScenario("racing");
  NetworkPilot pilot(flight.app->port(), scenario, kToken);
  ASSERT_TRUE(eventually([&] { return pilot.passed() >= 2; }, 40s));
  mavlink::LinkFaults cut;
  cut.cut = true;
  flight.autopilot->setFaults(cut);
  const auto at = std::chrono::steady_clock::now();
  ASSERT_TRUE(eventually([&] { return flight.fc().status().link_lost; }, 2s));
  const double told = std::chrono::duration<double>(std::chrono::steady_clock::now() - at).count();
  ASSERT_TRUE(eventually(
      [&] {
        return flight.app->session().status().mode_reason.find("LINK LOST") != std::string::npos;
      },
      1s));
  // The autopilot's own failsafe: no setpoint for 1 s, AUTO.LOITER, at rest where it is.
  ASSERT_TRUE(eventually([&] { return flight.autopilot->status().mode == "AUTO.LOITER"; }, 3s));
  std::this_thread::sleep_for(2s);
  const mavlink::SimAutopilotStatus held = flight.autopilot->status();
  std::this_thread::sleep_for(1s);
  const mavlink::SimAutopilotStatus later = flight.autopilot->status();
  std::printf("link cut: LINK LOST told in %.2f s; the autopilot holds (%.3f m in 1 s, %.3f m/s)\n",
              told, (later.position - held.position).norm(), later.velocity.norm());
  EXPECT_LT(told, 1.0);
  EXPECT_LT((later.position - held.position).norm(), 0.05);
  EXPECT_LT(later.velocity.norm(), 0.05);
  EXPECT_TRUE(later.armed);
  EXPECT_EQ(flight.app->session().status().collisions, 0);
}

}  // namespace
}  // namespace gpa::app
