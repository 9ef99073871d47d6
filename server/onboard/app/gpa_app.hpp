// gpa-server's application: one live flight (session/) behind the API server (api/). It
// advertises the session's channels, accepts the pilot's gaze, throttle and RC sticks on the client
// channels /operator/gaze, /operator/throttle and /operator/sticks, offers the session's services
// and the tunable planner settings as parameters, and logs (spdlog, with levels) what a person
// running it needs to know.
//
// The pilot: the connection whose upgrade URL carries ?token=<pilot token> becomes the pilot when
// it first advertises or publishes, if no other connection holds the role; the take_pilot service
// (with the token) takes it over, release_pilot gives it up, and closing the connection releases
// it. Every other connection is an observer: what it publishes on the operator channels is refused
// with a status error (at most one a second per channel), and the flight goes on.
//
// Training (training/): the training_* services run a volunteer's program on the session (each
// run a fresh flight, recorded when it ends by itself or is aborted), /training/status (latched)
// tells every change, GET /training/results.csv exports the results.
//
// An eye tracker (GpaAppConfig::gaze): its gaze goes to the session stamped with its own capture
// time; what it tells (connected, lost, stalled, dropped messages) goes to /session/events (kind
// "gaze") and the log; the status service reports it under "gaze".
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "server/onboard/api/api_server.hpp"
#include "server/onboard/app/cameras.hpp"
#include "server/onboard/app/flight_controller.hpp"
#include "server/onboard/record/recording.hpp"
#include "server/onboard/session/session.hpp"
#include "server/onboard/training/training.hpp"

namespace gpa::app {

struct GpaAppConfig {
  api::ApiServerConfig api;
  session::SessionConfig session;
  std::string scenario = "racing";  // a name (assets/scenarios) or a file
  std::string pilot_token;          // "": a random one
  // The pilot's gaze: "browser" (the pilot connection's /operator/gaze) or an eye tracker,
  // "pupil:tcp://HOST[:PORT][?surface=NAME]" (Pupil Capture's network API, hardware/pupil).
  std::string gaze = "browser";
  CameraOptions cameras;   // --rig, --fpv, --depth (cameras.hpp)
  VehicleOptions vehicle;  // --vehicle, --mavlink-*, --rc-throttle (flight_controller.hpp)
  bool autostart = true;   // run the clock from the start (the drone hovers until a pilot flies)
  std::filesystem::path
      results_dir;  // training results (training-results.jsonl); "": <temp>/gpa-training
  // record: every flight that runs is recorded (flight_recordings.hpp) into one MCAP file in
  // record_dir ("": <results_dir>/recordings). gpa-server records unless --no-record.
  bool record = false;
  std::filesystem::path record_dir;
  // The results page lists the `gpa-eval experiment` folders in experiments_dir ("":
  // <results_dir>/experiments; experiment_results.hpp).
  std::filesystem::path experiments_dir;
  record::RecordingOptions recording;
};

class GpaApp {
 public:
  // Loads the scenario and builds the session (throws std::invalid_argument naming what is wrong).
  explicit GpaApp(GpaAppConfig config);
  ~GpaApp();
  GpaApp(const GpaApp&) = delete;
  GpaApp& operator=(const GpaApp&) = delete;

  void start();  // listens (throws std::runtime_error naming the address) and runs the flight
  void stop();   // idempotent
  unsigned short port() const;
  const std::string& pilotToken() const;
  session::Session& session();
  api::ApiServer& api();
  training::Training& training();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// A random token of 16 hex digits (std::random_device).
std::string randomToken();

}  // namespace gpa::app
