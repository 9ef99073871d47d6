// gpa-server --replay FILE: a recorded flight served over the same protocol as a live one, so the
// console and Foxglove show it as they show a flight. Every channel of the recording is
// advertised with its topic, schema and encoding (latched and one-of-a-kind channels as the
// recording's channel metadata says) and played back by a replay::Player; /replay/status
// (gpa.ReplayStatus, latched) tells where the playback stands. Services: replay_status,
// replay_play, replay_pause, replay_seek {"position_s"} (seconds from the recording's start),
// replay_speed {"speed"} (0.25 .. 4), and ping. Observers only: a replay never flies, so client
// channels (gaze, throttle) are refused, and nothing here reaches a vehicle.
#pragma once

#include <filesystem>
#include <memory>

#include "server/onboard/api/api_server.hpp"

namespace gpa::app {

struct ReplayAppConfig {
  api::ApiServerConfig api;
  std::filesystem::path file;
  double speed = 1.0;
  bool autoplay = true;  // play from the start once listening
};

class ReplayApp {
 public:
  // Reads the recording; throws mcap::McapError naming the file when it cannot be played.
  explicit ReplayApp(ReplayAppConfig config);
  ~ReplayApp();
  ReplayApp(const ReplayApp&) = delete;
  ReplayApp& operator=(const ReplayApp&) = delete;

  void start();  // listens (throws std::runtime_error naming the address) and plays
  void stop();   // idempotent
  unsigned short port() const;
  api::ApiServer& api();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpa::app
