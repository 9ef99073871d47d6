// gpa-autopilot: the embedded simulator served as a PX4-like (or ArduPilot-like) MAVLink 2
// autopilot (hardware/mavlink/sim_autopilot.hpp), for flying gpa-server's MAVLink vehicle link
// without a flight controller (hardware/README.md, MAVLink). Reads link faults and the safety
// pilot's take-over from stdin, one command a line.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>

#include "hardware/mavlink/sim_autopilot.hpp"
#include "hardware/sim/scenario.hpp"

namespace {

const char* const kUsage =
    "usage: gpa-autopilot [--scenario NAME|FILE] [--mavlink URI] [--autopilot px4|ardupilot]\n"
    "                     [--origin X,Y,Z] [--north-yaw-deg D] [--drop P] [--delay-ms MS]\n"
    "                     [--corrupt P] [--seed N] [--offboard-loss-s S]\n"
    "                     [--signing-passphrase S | --signing-key HEX] [--require-signing]\n"
    "\n"
    "Serves the embedded simulator's quadrotor as a MAVLink 2 autopilot in real time, disarmed at\n"
    "the scenario's start (default racing). --mavlink: udpout://ADDR:PORT (default\n"
    "udpout://127.0.0.1:14540, as PX4's SITL talks to an offboard program), udpin://ADDR:PORT\n"
    "(port 0: a free one) or serial://DEVICE:BAUD. Its local NED origin is --origin in the\n"
    "scenario's world (default: the floor under the start), north along --north-yaw-deg (default\n"
    "90: ENU), as gpa-server assumes by default. --drop, --corrupt: the probability a frame is\n"
    "lost or has a bit flipped, both ways; --delay-ms: latency added both ways; --seed: their\n"
    "randomness. --offboard-loss-s: OFFBOARD falls back to a hold after this long without a\n"
    "setpoint (PX4's COM_OF_LOSS_T, default 1).\n"
    "Prints \"gpa-autopilot: PX4 on udp ADDR:PORT ...\" and \"mavlink port N\", then reads "
    "commands\n"
    "on stdin: cut, restore, drop P, delay MS, corrupt P, takeover (the safety pilot switches to\n"
    "position mode), status (one JSON line), quit.\n";

[[noreturn]] void usageError(const std::string& message) {
  std::cerr << "gpa-autopilot: " << message << "\n" << kUsage;
  std::exit(2);
}

double number(const std::string& flag, const std::string& text) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == text.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  usageError(flag + ": expected a number, got '" + text + "'");
}

std::atomic<bool> g_stop{false};

}  // namespace

int main(int argc, char** argv) {
  using namespace gpa;
  std::string scenario_name = "racing", uri = "udpout://127.0.0.1:14540";
  mavlink::SimAutopilotConfig config;
  std::optional<Eigen::Vector3d> origin;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--scenario") {
      scenario_name = value();
    } else if (a == "--mavlink") {
      uri = value();
    } else if (a == "--autopilot") {
      const std::string v = value();
      if (v == "px4") {
        config.personality = mavlink::Autopilot::kPx4;
      } else if (v == "ardupilot") {
        config.personality = mavlink::Autopilot::kArduPilot;
      } else {
        usageError("--autopilot: px4 or ardupilot, got '" + v + "'");
      }
    } else if (a == "--origin") {
      std::istringstream in(value());
      Eigen::Vector3d o;
      char c1 = 0, c2 = 0;
      if (!(in >> o.x() >> c1 >> o.y() >> c2 >> o.z()) || c1 != ',' || c2 != ',' || !o.allFinite())
        usageError("--origin: expected X,Y,Z");
      origin = o;
    } else if (a == "--north-yaw-deg") {
      config.frames.north_yaw = number(a, value()) * std::numbers::pi / 180.0;
    } else if (a == "--drop") {
      config.faults.drop = number(a, value());
    } else if (a == "--corrupt") {
      config.faults.corrupt = number(a, value());
    } else if (a == "--delay-ms") {
      config.faults.delay_s = number(a, value()) * 1e-3;
    } else if (a == "--seed") {
      config.seed = static_cast<std::uint32_t>(number(a, value()));
    } else if (a == "--offboard-loss-s") {
      config.offboard_loss_s = number(a, value());
    } else if (a == "--signing-passphrase") {
      config.signing_key = mavlink::keyFromPassphrase(value());
    } else if (a == "--signing-key") {
      try {
        config.signing_key = mavlink::keyFromHex(value());
      } catch (const std::invalid_argument& e) {
        usageError(std::string("--signing-key: ") + e.what());
      }
    } else if (a == "--require-signing") {
      config.require_signing = true;
    } else {
      usageError("unknown option '" + a + "'");
    }
  }
  try {
    const sim::Scenario scenario = sim::loadScenario(scenario_name);
    config.frames.origin = origin.value_or(
        Eigen::Vector3d(scenario.start.position.x(), scenario.start.position.y(), 0.0));
    config.floor_z = 0.0;
    mavlink::SimAutopilot autopilot(config, mavlink::openTransport(uri), scenario.start.position,
                                    scenario.start.yaw);
    const mavlink::SimAutopilotStatus s = autopilot.status();
    std::cout << "gpa-autopilot: " << mavlink::toString(config.personality) << " on " << s.transport
              << ", scenario " << scenario.name << "\n"
              << "mavlink port " << autopilot.localPort() << std::endl;
    std::signal(SIGINT, [](int) { g_stop = true; });
    std::signal(SIGTERM, [](int) { g_stop = true; });
    std::thread input([&] {
      std::string line;
      mavlink::LinkFaults faults = config.faults;
      while (!g_stop && std::getline(std::cin, line)) {
        std::istringstream in(line);
        std::string command;
        in >> command;
        double v = 0.0;
        try {
          if (command == "cut") {
            faults.cut = true;
          } else if (command == "restore") {
            faults.cut = false;
          } else if (command == "drop" && in >> v) {
            faults.drop = v;
          } else if (command == "corrupt" && in >> v) {
            faults.corrupt = v;
          } else if (command == "delay" && in >> v) {
            faults.delay_s = v * 1e-3;
          } else if (command == "takeover") {
            autopilot.takeOver();
            std::cout << "ok takeover" << std::endl;
            continue;
          } else if (command == "status") {
            const mavlink::SimAutopilotStatus st = autopilot.status();
            std::printf(
                "{\"armed\":%s,\"mode\":\"%s\",\"position\":[%.3f,%.3f,%.3f],"
                "\"setpoints_received\":%llu,\"commands_received\":%llu,\"frames_in\":%llu,"
                "\"frames_out\":%llu,\"frames_dropped\":%llu,\"frames_corrupted\":%llu,"
                "\"bad_checksum\":%llu,\"heard_companion\":%s}\n",
                st.armed ? "true" : "false", st.mode.c_str(), st.position.x(), st.position.y(),
                st.position.z(), static_cast<unsigned long long>(st.setpoints_received),
                static_cast<unsigned long long>(st.commands_received),
                static_cast<unsigned long long>(st.frames_in),
                static_cast<unsigned long long>(st.frames_out),
                static_cast<unsigned long long>(st.frames_dropped),
                static_cast<unsigned long long>(st.frames_corrupted),
                static_cast<unsigned long long>(st.parser.bad_checksum),
                st.heard_companion ? "true" : "false");
            std::fflush(stdout);
            continue;
          } else if (command == "quit") {
            break;
          } else if (!command.empty()) {
            std::cout << "error unknown command '" << line << "'" << std::endl;
            continue;
          } else {
            continue;
          }
          autopilot.setFaults(faults);
          std::cout << "ok " << command << std::endl;
        } catch (const std::invalid_argument& e) {
          std::cout << "error " << e.what() << std::endl;
        }
      }
      g_stop = true;
    });
    input.detach();  // blocked in getline until stdin closes; exit() ends it
    while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::cout << "gpa-autopilot: stopped" << std::endl;
    std::_Exit(0);  // the stdin thread may still block in getline
  } catch (const std::exception& e) {
    std::cerr << "gpa-autopilot: " << e.what() << "\n";
    return 1;
  }
}
