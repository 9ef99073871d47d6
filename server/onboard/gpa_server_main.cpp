// gpa-server: the onboard server. One live flight on the embedded simulator, the console (web/)
// and the foxglove.websocket.v1 API on one port (server/README.md, gpa-server and The protocol).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/pupil/pupil_client.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/files/mcap/mcap_records.hpp"
#include "server/files/optimizer_config_io.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "server/onboard/app/replay_app.hpp"

namespace {

const char* const kUsage =
    "usage: gpa-server [--config FILE] [--scenario NAME|FILE] [--bind ADDR] [--port N]\n"
    "                  [--pilot-token T] [--realtime|--fast] [--web-root DIR] [--snapshot-dir "
    "DIR]\n"
    "                  [--results-dir DIR] [--record-dir DIR | --no-record]\n"
    "                  [--experiments-dir DIR]\n"
    "                  [--record-compression zstd|lz4|none] [--replay FILE [--replay-speed X]\n"
    "                  [--replay-paused]] [--gaze "
    "browser|pupil:tcp://HOST[:PORT][?surface=NAME]]\n"
    "                  [--rig FILE] [--fpv SOURCE] [--depth SOURCE] [--log-level LEVEL]\n"
    "                  [--vehicle sim|mavlink:URI] [--rc-throttle N] [--vehicle-origin X,Y,Z]\n"
    "                  [--vehicle-north-yaw-deg D] [--mavlink-signing-passphrase S |\n"
    "                  --mavlink-signing-key HEX] [--mavlink-require-signing]\n"
    "\n"
    "Runs one live flight of the scenario (default racing) on the embedded simulator and serves "
    "the\n"
    "console and the foxglove.websocket.v1 API on http://ADDR:PORT (default 127.0.0.1:8080; --port "
    "0\n"
    "picks a free port). Prints \"listening on http://ADDR:PORT\" and the pilot token (random "
    "unless\n"
    "given): the connection whose URL carries ?token=<T> flies the drone by /operator/gaze (or\n"
    "/operator/sticks in an rc flight) and /operator/throttle. --realtime (default) paces the\n"
    "simulation to the wall clock; --fast runs it as fast as the CPU allows. --config: a planner "
    "config (assets/config/planner.json's format).\n"
    "--snapshot-dir: where the save_snapshot service writes replans as gpa-plan problems\n"
    "(default: <temp>/gpa-snapshots).\n"
    "--results-dir: where volunteer training results are kept (training-results.jsonl, appended;\n"
    "GET /training/results.csv exports them); created if missing (default: "
    "$XDG_DATA_HOME/gpa-console\n"
    "or ~/.local/share/gpa-console).\n"
    "--record-dir: where every flight is recorded, one MCAP file each (every channel, what the\n"
    "planner consumed, metadata and the scenario and config files; the recordings service lists\n"
    "them, GET /recordings/download?file=NAME gives one; default: <results-dir>/recordings).\n"
    "--experiments-dir: the folders `gpa-eval experiment --out` wrote, which the console's\n"
    "results page (results.html) shows (default: <results-dir>/experiments).\n"
    "--no-record: record nothing. --record-compression: the chunks' (default zstd).\n"
    "--replay: serve a recording instead of flying (observers only: nothing flies): its channels\n"
    "as recorded, /replay/status, and the replay_play, replay_pause, replay_seek {position_s} and\n"
    "replay_speed {speed} services; --replay-speed 0.25..4 (default 1); --replay-paused: wait for\n"
    "replay_play.\n"
    "--gaze: where the pilot's gaze comes from: browser (default: the pilot connection's\n"
    "/operator/gaze) or a Pupil Core eye tracker through Pupil Capture's network API (Pupil\n"
    "Remote's port, 50020 by default; surface=NAME: the gaze on that surface, the FPV panel; "
    "without\n"
    "it, the world camera's gaze). The console's mouse gaze is then refused.\n"
    "--fpv, --depth: where the FPV and the depth camera's frames come from: sim (default: the\n"
    "simulator renders them), v4l2:/dev/videoN, or gst:PIPELINE (a GStreamer pipeline through\n"
    "OpenCV; depth as 16-bit GRAY16_LE). A real camera needs --rig: a rig file "
    "(assets/config/rigs,\n"
    "the schema beside them) with each camera's intrinsics, T_body_camera and rate.\n"
    "--vehicle: sim (default: the embedded simulator) or a flight controller over MAVLink 2:\n"
    "mavlink:udpin://ADDR:PORT (listen, as for PX4's SITL on 14540; port 0: a free one, printed\n"
    "as \"mavlink port: N\"), mavlink:udpout://ADDR:PORT or mavlink:serial://DEVICE:BAUD. The\n"
    "server never arms it: the pilot's arm, offboard|guided, hold, land and disarm services do.\n"
    "Its NED origin lies at --vehicle-origin in the scenario's world (default: the floor under "
    "the\n"
    "start), north at --vehicle-north-yaw-deg (default 90: ENU); its geofence is the scenario's\n"
    "bounds. --rc-throttle N: the radio's RC channel N (RC_CHANNELS, 1000..2000 us) is the\n"
    "throttle. --mavlink-signing-*: sign and verify frames with this key (the passphrase's\n"
    "SHA-256, or 64 hex digits); --mavlink-require-signing refuses unsigned frames.\n"
    "--log-level: trace, debug, info (default), warn, error, off. SIGINT/SIGTERM stop it "
    "cleanly.\n";

[[noreturn]] void usageError(const std::string& message) {
  std::cerr << "gpa-server: " << message << "\n" << kUsage;
  std::exit(2);
}

std::string defaultWebRoot() {
  if (const char* e = std::getenv("GPA_WEB_DIR"); e != nullptr && *e != '\0') return e;
#ifdef GPA_WEB_DIR
  return GPA_WEB_DIR;
#else
  return "web";
#endif
}

// $XDG_DATA_HOME/gpa-console, else ~/.local/share/gpa-console ("" when neither is set).
std::filesystem::path defaultResultsDir() {
  if (const char* x = std::getenv("XDG_DATA_HOME"); x != nullptr && *x == '/')
    return std::filesystem::path(x) / "gpa-console";
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0')
    return std::filesystem::path(h) / ".local" / "share" / "gpa-console";
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  // The log goes to standard error; standard output carries only what a script reads (the address).
  spdlog::set_default_logger(spdlog::stderr_color_mt("gpa-server"));
  gpa::app::GpaAppConfig config;
  gpa::app::ReplayAppConfig replay;
  bool no_record = false;
  config.api.port = 8080;
  config.api.web_root = defaultWebRoot();
  std::string planner_config;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    } else if (a == "--config") {
      planner_config = value();
    } else if (a == "--scenario") {
      config.scenario = value();
    } else if (a == "--bind") {
      config.api.bind = value();
    } else if (a == "--port") {
      const std::string v = value();
      std::size_t used = 0;
      long port = -1;
      try {
        port = std::stol(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || port < 0 || port > 65535)
        usageError("--port: expected 0..65535, got \"" + v + "\"");
      config.api.port = static_cast<unsigned short>(port);
    } else if (a == "--pilot-token") {
      config.pilot_token = value();
      if (config.pilot_token.empty()) usageError("--pilot-token: must not be empty");
    } else if (a == "--realtime") {
      config.session.realtime = true;
    } else if (a == "--fast") {
      config.session.realtime = false;
    } else if (a == "--snapshot-dir") {
      config.session.snapshot_dir = value();
    } else if (a == "--results-dir") {
      config.results_dir = value();
      if (config.results_dir.empty()) usageError("--results-dir: must not be empty");
    } else if (a == "--experiments-dir") {
      config.experiments_dir = value();
      if (config.experiments_dir.empty()) usageError("--experiments-dir: must not be empty");
    } else if (a == "--record-dir") {
      config.record_dir = value();
      if (config.record_dir.empty()) usageError("--record-dir: must not be empty");
    } else if (a == "--replay") {
      replay.file = value();
      if (replay.file.empty()) usageError("--replay: must not be empty");
    } else if (a == "--replay-speed") {
      const std::string v = value();
      std::size_t used = 0;
      try {
        replay.speed = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || !(replay.speed >= 0.25 && replay.speed <= 4.0))
        usageError("--replay-speed: expected 0.25 .. 4, got \"" + v + "\"");
    } else if (a == "--replay-paused") {
      replay.autoplay = false;
    } else if (a == "--no-record") {
      no_record = true;
    } else if (a == "--record-compression") {
      const std::string c = value();
      if (!gpa::mcap::parseCompression(c, config.recording.writer.compression))
        usageError("--record-compression: expected zstd, lz4 or none, got \"" + c + "\"");
    } else if (a == "--gaze") {
      config.gaze = value();
      if (config.gaze != "browser") {
        try {
          gpa::pupil::parsePupilEndpoint(config.gaze);
        } catch (const std::invalid_argument& e) {
          usageError(e.what());
        }
      }
    } else if (a == "--rig") {
      config.cameras.rig = value();
      if (config.cameras.rig.empty()) usageError("--rig: must not be empty");
    } else if (a == "--fpv") {
      config.cameras.fpv = value();
    } else if (a == "--depth") {
      config.cameras.depth = value();
    } else if (a == "--vehicle") {
      config.vehicle.vehicle = value();
    } else if (a == "--rc-throttle") {
      const std::string v = value();
      std::size_t used = 0;
      int channel = -1;
      try {
        channel = std::stoi(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || channel < 1 || channel > 18)
        usageError("--rc-throttle: expected an RC channel 1..18, got \"" + v + "\"");
      config.vehicle.rc_throttle_channel = channel;
    } else if (a == "--vehicle-origin") {
      const std::string v = value();
      std::istringstream in(v);
      Eigen::Vector3d o;
      char c1 = 0, c2 = 0;
      if (!(in >> o.x() >> c1 >> o.y() >> c2 >> o.z()) || c1 != ',' || c2 != ',' ||
          !o.allFinite() || !in.eof())
        usageError("--vehicle-origin: expected X,Y,Z in metres, got \"" + v + "\"");
      config.vehicle.origin = o;
    } else if (a == "--vehicle-north-yaw-deg") {
      const std::string v = value();
      std::size_t used = 0;
      double d = NAN;
      try {
        d = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || !std::isfinite(d))
        usageError("--vehicle-north-yaw-deg: expected degrees, got \"" + v + "\"");
      config.vehicle.north_yaw_deg = d;
    } else if (a == "--mavlink-signing-passphrase") {
      config.vehicle.signing_passphrase = value();
      if (config.vehicle.signing_passphrase.empty())
        usageError("--mavlink-signing-passphrase: must not be empty");
    } else if (a == "--mavlink-signing-key") {
      config.vehicle.signing_key = value();
    } else if (a == "--mavlink-require-signing") {
      config.vehicle.require_signing = true;
    } else if (a == "--web-root") {
      config.api.web_root = value();
    } else if (a == "--log-level") {
      const std::string v = value();
      const auto level = spdlog::level::from_str(v);
      if (level == spdlog::level::off && v != "off")
        usageError("--log-level: expected trace, debug, info, warn, error or off, got \"" + v +
                   "\"");
      spdlog::set_level(level);
    } else {
      usageError("unknown argument \"" + a + "\"");
    }
  }
  if (no_record && !config.record_dir.empty())
    usageError("--no-record and --record-dir: give one of them");
  config.record = !no_record;
  if (!std::filesystem::is_directory(config.api.web_root)) {
    std::cerr << "gpa-server: --web-root: " << config.api.web_root << " is not a directory\n";
    return 2;
  }
  if (config.results_dir.empty()) {
    config.results_dir = defaultResultsDir();
    if (config.results_dir.empty()) {
      std::cerr << "gpa-server: --results-dir: no default (neither XDG_DATA_HOME nor HOME is set): "
                   "give one\n";
      return 2;
    }
  }
  // SIGINT and SIGTERM are waited for below, by this thread alone: block them before any thread
  // starts.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (!replay.file.empty()) {  // a recording served: nothing flies
    try {
      replay.api = config.api;
      replay.api.name = "gpa-server (replay)";
      gpa::app::ReplayApp app(replay);
      app.start();
      std::cout << "listening on http://" << config.api.bind << ":" << app.port() << "\n"
                << "replaying " << replay.file.string() << std::endl;
      int received = 0;
      sigwait(&signals, &received);
      spdlog::info("{}: shutting down", received == SIGINT ? "SIGINT" : "SIGTERM");
      app.stop();
    } catch (const std::exception& e) {
      std::cerr << "gpa-server: --replay: " << e.what() << "\n";
      return 1;
    }
    return 0;
  }
  try {
    if (!planner_config.empty())
      config.session.runtime.planner.optimizer = gpa::server::loadOptimizerConfig(planner_config);
    gpa::app::GpaApp app(config);
    app.start();
    std::cout << "listening on http://" << config.api.bind << ":" << app.port() << "\n"
              << "pilot token: " << app.pilotToken() << "\n"
              << "pilot URL: http://" << config.api.bind << ":" << app.port()
              << "/?token=" << app.pilotToken() << std::endl;
    if (const auto& fc = app.session().config().flight_controller) {
      std::cout << "mavlink port: " << fc->localPort() << std::endl;
      spdlog::info("vehicle: a flight controller over MAVLink 2 ({}); never armed by the server",
                   fc->status().transport);
    }
    int received = 0;
    sigwait(&signals, &received);
    spdlog::info("{}: shutting down", received == SIGINT ? "SIGINT" : "SIGTERM");
    app.stop();
  } catch (const std::exception& e) {
    std::cerr << "gpa-server: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
