// GpaApp's state, shared by the files that make gpa-server's application (private to
// server/onboard/app): gpa_app.cpp wires the channels, the handlers and the worker thread;
// session_services.cpp and training_services.cpp add the services; pilot_role and parameters serve
// the client channels and the parameters.
//
// Service calls run on the worker thread, one at a time in the order they came (a reset builds a
// new flight): never on the I/O thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "hardware/pupil/pupil_client.hpp"
#include "server/onboard/app/flight_recordings.hpp"
#include "server/onboard/app/gaze_validation.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "server/onboard/app/pilot_role.hpp"
#include "server/onboard/session/job_worker.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::app {

// Wall-clock time, ns since the epoch (the messages' timestamps).
std::uint64_t wallNowNs();
// A number of a service's reply, or null when there is none.
nlohmann::json numberOrNull(const std::optional<double>& v);
// A validation's result as the services give it: accuracy_deg, precision_deg, samples, targets.
nlohmann::json validationJson(const GazeValidation::Result& result);
// A service's success payload: `extra` with "ok": true and the message.
std::string okReply(const std::string& message);
std::string okReply(const std::string& message, nlohmann::json extra);

// A service's body: the request (an object; {} when the call sent none) and the reply to give.
// It runs on the worker thread; an exception it throws becomes the call's failure.
using ServiceBody =
    std::function<void(const api::ClientContext&, const nlohmann::json&, api::ServiceReply&)>;
using AddService = std::function<void(const std::string& name, const std::string& request_schema,
                                      ServiceBody body)>;

inline constexpr const char* kEmptySchema = R"({"type":"object","properties":{}})";

struct GpaApp::Impl {
  GpaAppConfig config;
  api::ApiServer server;
  std::array<std::uint32_t, session::kTopicCount> channel{};
  std::uint32_t training_channel = 0;
  std::uint32_t calibration_channel = 0,
                static_channel = 0;  // latched: published once, at the start
  std::string calibration_message, static_message;
  std::unique_ptr<training::Training> training;
  // The flight recordings (null: --no-record), and each topic's channel in them (kNoChannel: not
  // recorded). Declared before the session, which ends the last recording as it closes.
  std::unique_ptr<FlightRecordings> recordings;
  static constexpr std::size_t kNoChannel = ~std::size_t{0};
  std::array<std::size_t, session::kTopicCount> record_channel{};
  std::unique_ptr<session::Session> session;
  PilotRole pilot;
  std::unique_ptr<pupil::PupilClient> eye;   // the eye tracker, when it is the gaze source
  std::optional<GazeValidation> validation;  // its validation (with an eye tracker only)
  mutable std::mutex validation_mutex;
  std::optional<GazeValidation::Result> last_validation;  // the newest validation's result
  std::uint64_t last_validation_ns = 0;                   // when it ended (wall clock)

  bool started = false;
  std::atomic<bool> stopped{false};

  // Service calls and the flight's end run here, not on the I/O or control thread (a reset
  // builds a new flight): every one, in order (each caller waits for its reply); stop() closes it
  // once the calls already posted have run. Last: closed and destroyed first.
  session::JobWorker<std::function<void()>> worker{session::Backlog::kEveryJob,
                                                   [](std::function<void()>& job) { job(); }};

  explicit Impl(GpaAppConfig c);

  // ---- The worker and the services (gpa_app.cpp) ----
  void post(std::function<void()> job);
  void addServices();

  // ---- The session's services: start, stop, reset, select_scenario, take_pilot, release_pilot,
  // save_snapshot, status (session_services.cpp) ----
  void addSessionServices(const AddService& service);

  // ---- The eye tracker's validation (gaze_services.cpp) ----
  void addGazeServices(const AddService& service);

  // ---- The flight controller's commands: arm, disarm, offboard, guided, hold, land
  // (vehicle_services.cpp) ----
  void addVehicleServices(const AddService& service);

  // ---- Training (training_services.cpp) ----
  void addTrainingServices(const AddService& service);
  nlohmann::json trainingStatus() const;
  void publishTraining();
  void trainingEvent(const std::string& message);
  // Records a run (Training::record, or Training::abort when `aborted`) and tells: the event, the
  // status channel. A row that could not be appended to the file stays in memory; the error is
  // told in `note`, not thrown.
  std::optional<training::ResultRow> recordRun(const session::FlightReport& report, bool aborted,
                                               std::string& note);
  // Stops the running run and records it (aborted, unless it had just ended by itself).
  std::optional<training::ResultRow> abortRun(std::string& note);
  // Session::onFlightEnd, handed over to the worker thread.
  void onFlightEnded(const session::FlightReport& report);

  // ---- The flight recordings (recording_services.cpp) ----
  void setUpRecordings(const std::filesystem::path& results_dir);  // before the channels
  void recordTopic(session::Topic topic, const session::ChannelSchema& schema);
  void recordLatched(const std::string& topic, const session::ChannelSchema& schema,
                     const std::string& message);
  std::size_t training_record_channel = kNoChannel;
  void beginRecording(const session::FlightReport& report);  // (the control thread)
  void endRecording(const session::FlightReport& report);    // (the control or closing thread)
  std::optional<std::string> recordingOf(int flight) const;  // its recording's file name
  void addRecordingServices(const AddService& service);      // recordings, /recordings/download
  // ---- The experiments' results (experiment_services.cpp): experiments, /experiments/file ----
  std::filesystem::path experiments_dir;
  void addExperimentServices(const AddService& service);
  // "" unless a training run flies (then why a reset or another scenario must wait).
  std::string refuseDuringRun() const;
  // GET /training/results.csv[?volunteer=ID].
  api::HttpRouteResponse resultsCsvRoute(const api::HttpQuery& query);
};

}  // namespace gpa::app
