#include "server/onboard/app/gpa_app.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>

#include "hardware/pupil/surface_markers.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/app/app_impl.hpp"
#include "server/onboard/app/parameters.hpp"
#include "server/onboard/app/service_request.hpp"
#include "server/onboard/session/flight_controller_messages.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;

constexpr const char* kTrainingTopic = "/training/status";

}  // namespace

std::uint64_t wallNowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string okReply(const std::string& message) { return okReply(message, json::object()); }

std::string okReply(const std::string& message, json extra) {
  extra["ok"] = true;
  extra["message"] = message;
  return extra.dump();
}

std::string randomToken() {
  std::random_device rd;
  std::uniform_int_distribution<int> digit(0, 15);
  std::string t;
  for (int i = 0; i < 16; ++i) t.push_back("0123456789abcdef"[digit(rd)]);
  return t;
}

namespace {

// "" for the browser's gaze, else the eye tracker's name; throws std::invalid_argument.
std::string deviceGaze(const std::string& gaze) {
  if (gaze == "browser") return {};
  if (gaze.starts_with("pupil:")) return "pupil";
  throw std::invalid_argument("--gaze " + gaze +
                              ": expected browser or pupil:tcp://HOST[:PORT][?surface=NAME]");
}

// GET /surface/marker.svg?id=N: the tag36h11 AprilTag N (0..586), for an eye tracker's surface
// tracker to find the console's FPV panel (hardware/pupil/surface_markers.hpp).
api::HttpRouteResponse markerRoute(const api::HttpQuery& query) {
  auto bad = [](const std::string& why) {
    return api::HttpRouteResponse{400, "text/plain; charset=utf-8", {}, why + "\n"};
  };
  for (const auto& [name, value] : query)
    if (name != "id") return bad("unknown query parameter \"" + name + "\" (id)");
  const auto it = query.find("id");
  if (it == query.end()) return bad("id: missing (a tag36h11 id, 0..586)");
  int id = -1;
  const std::string& v = it->second;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), id);
  if (ec != std::errc() || end != v.data() + v.size() || id < 0 || id >= pupil::kTag36h11Count)
    return bad("id: expected a tag36h11 id, 0..586, got \"" + v.substr(0, 40) + "\"");
  return {200,
          "image/svg+xml",
          {{"Cache-Control", "max-age=86400"}},
          pupil::markerSvg(pupil::tag36h11Marker(id))};
}

}  // namespace

GpaApp::Impl::Impl(GpaAppConfig c)
    : config(std::move(c)),
      server(config.api),
      pilot(config.pilot_token, deviceGaze(config.gaze)) {}

void GpaApp::Impl::post(std::function<void()> job) {
  if (!worker.submit(std::move(job))) spdlog::warn("gpa-server is stopping: a job was not run");
}

void GpaApp::Impl::addServices() {
  const AddService service = [this](const std::string& name, const std::string& request_schema,
                                    ServiceBody body) {
    server.addService(
        name, "gpa/" + name, request_schema,
        R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"}}})",
        [this, name, body](const api::ClientContext& client, std::string_view request,
                           api::ServiceReply reply) {
          json j;
          if (const std::string e = parseServiceRequest(request, j); !e.empty())
            return reply(false, e);
          post([this, client, j, body, reply, name]() mutable {
            try {
              body(client, j, reply);
            } catch (const std::exception& e) {
              spdlog::warn("service {}: {}", name, e.what());
              reply(false, e.what());
            }
          });
        });
  };
  addSessionServices(service);
  addGazeServices(service);
  addVehicleServices(service);
  addTrainingServices(service);
  addRecordingServices(service);
  addExperimentServices(service);
  // ping answers on the I/O thread at once (the console estimates the clock offset and the
  // round trip from it): not queued behind a reset on the worker.
  server.addService(
      "ping", "gpa/ping", kEmptySchema,
      R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"},"server_time_ns":{"type":"integer"}}})",
      [](const api::ClientContext&, std::string_view request, api::ServiceReply reply) {
        json j;
        if (const std::string e = parseServiceRequest(request, j); !e.empty())
          return reply(false, e);
        reply(true, okReply("pong", {{"server_time_ns", wallNowNs()}}));
      });
}

GpaApp::GpaApp(GpaAppConfig config) {
  if (config.pilot_token.empty()) config.pilot_token = randomToken();
  configureCameras(config.cameras, config.session);  // throws naming the option
  sim::Scenario scenario =
      sim::loadScenario(config.scenario);                      // throws naming the scenario or file
  configureVehicle(config.vehicle, scenario, config.session);  // throws naming the option
  impl_ = std::make_unique<Impl>(std::move(config));
  Impl& m = *impl_;
  using session::Topic;
  const std::filesystem::path results_dir =
      m.config.results_dir.empty() ? std::filesystem::temp_directory_path() / "gpa-training"
                                   : m.config.results_dir;
  m.setUpRecordings(results_dir);
  m.experiments_dir =
      m.config.experiments_dir.empty() ? results_dir / "experiments" : m.config.experiments_dir;
  auto add = [&](Topic topic, const session::ChannelSchema& schema) {
    // Events and replan records are each one of a kind: never replaced by a newer one in a queue.
    const bool every = topic == Topic::kSessionEvents || topic == Topic::kPlanStats;
    m.channel[static_cast<std::size_t>(topic)] = m.server.addChannel(
        session::topicName(topic), "json", schema.name, schema.schema, false, every);
    m.recordTopic(topic, schema);
  };
  add(Topic::kVehicleState, session::vehicleStateSchema());
  add(Topic::kTf, session::frameTransformSchema());
  add(Topic::kFpvImage, session::compressedImageSchema());
  add(Topic::kFpvAnnotations, session::imageAnnotationsSchema());
  add(Topic::kScene, session::sceneUpdateSchema());
  add(Topic::kPlanStats, session::planStatsSchema());
  add(Topic::kSessionMetrics, session::sessionMetricsSchema());
  add(Topic::kSessionEvents, session::sessionEventsSchema());
  if (m.config.session.flight_controller)
    add(Topic::kFlightController, session::flightControllerSchema());
  m.training_channel = m.server.addChannel(kTrainingTopic, "json", "gpa.TrainingStatus",
                                           training::trainingStatusSchema(), true);
  if (m.recordings)
    m.training_record_channel = m.recordings->addChannel(
        {kTrainingTopic, "gpa.TrainingStatus", training::trainingStatusSchema()},
        training::trainingStatusJson(training::TrainingStatus{}));
  // The FPV camera, latched (each subscriber gets it at once): its calibration, and where it sits
  // on the body (/tf_static, as ROS and Foxglove name the transforms that never change), so that a
  // console can project the scene into the video and draw the camera's frustum.
  {
    const geometry::CameraModel& fpv = m.config.session.fpv_camera;
    const geometry::PinholeIntrinsics& k = fpv.intrinsics;
    const session::ChannelSchema calibration = session::cameraCalibrationSchema();
    const session::ChannelSchema transform = session::frameTransformSchema();
    m.calibration_channel =
        m.server.addChannel("/fpv/calibration", "json", calibration.name, calibration.schema, true);
    m.static_channel =
        m.server.addChannel("/tf_static", "json", transform.name, transform.schema, true);
    const std::uint64_t now = wallNowNs();
    m.calibration_message =
        session::cameraCalibrationJson(now, "fpv", k.width, k.height, k.fx, k.fy, k.cx, k.cy);
    m.static_message =
        session::frameTransformJson(now, "body", "fpv", fpv.body_from_camera.translation(),
                                    Eigen::Quaterniond(fpv.body_from_camera.linear()));
    m.recordLatched("/fpv/calibration", calibration, m.calibration_message);
    m.recordLatched("/tf_static", transform, m.static_message);
  }
  m.training = std::make_unique<training::Training>(results_dir);
  for (const std::string& w : m.training->loadWarnings()) spdlog::warn("{}", w);
  m.server.addHttpRoute("/training/results.csv",
                        [&m](const api::HttpQuery& q) { return m.resultsCsvRoute(q); });
  m.server.addHttpRoute("/surface/marker.svg", markerRoute);

  api::ApiHandlers handlers;
  handlers.client_message = [&m](const api::ClientContext& c, const api::ClientChannel& ch,
                                 std::string_view payload) {
    return m.pilot.onMessage(*m.session, c, ch, payload);
  };
  handlers.client_advertise = [&m](const api::ClientContext& c, const api::ClientChannel& ch) {
    return m.pilot.onAdvertise(c, ch);
  };
  handlers.client_closed = [&m](const api::ClientContext& c) { m.pilot.closed(c.id); };
  handlers.get_parameters = [&m](const std::vector<std::string>& names) {
    return getParameters(*m.session, names);
  };
  handlers.set_parameter = [&m](const api::ClientContext& c, const api::Parameter& p) {
    return setParameter(*m.session, c, p,
                        [&m](std::function<void()> job) { m.post(std::move(job)); });
  };
  m.server.setHandlers(std::move(handlers));
  m.addServices();

  // What the runtime consumed: in the recordings only (no API channel).
  m.recordTopic(Topic::kInputGaze, session::inputGazeSchema());
  m.recordTopic(Topic::kInputThrottle, session::inputThrottleSchema());
  m.recordTopic(Topic::kInputSticks, session::inputSticksSchema());
  m.recordTopic(Topic::kInputDepth, session::rawImageSchema());
  m.recordTopic(Topic::kInputDepthPose, session::poseInFrameSchema());
  m.recordTopic(Topic::kInputVehicle, session::vehicleSampleSchema());
  m.recordTopic(Topic::kOutputSetpoint, session::setpointSchema());
  m.config.session.gaze_source = m.config.gaze == "browser" ? "browser" : "pupil";
  auto* server = &m.server;
  auto channels = m.channel;
  FlightRecordings* recordings = m.recordings.get();
  const auto recorded = m.record_channel;
  m.session = std::make_unique<session::Session>(
      m.config.session, std::move(scenario),
      [server, channels, recordings, recorded](Topic topic, std::uint64_t ns, std::string payload) {
        const std::size_t i = static_cast<std::size_t>(topic);
        if (recordings && recorded[i] != Impl::kNoChannel)
          recordings->record(recorded[i], ns, payload);
        const std::uint32_t channel = channels[i];
        if (channel != 0) server->publish(channel, ns, std::move(payload));  // 0: not advertised
      },
      [server, channels, recordings](Topic topic) {
        // A recording wants everything; the console only what it subscribed to.
        return (recordings && recordings->active()) ||
               server->subscriberCount(channels[static_cast<std::size_t>(topic)]) > 0;
      });
  m.session->onFlightEnd(
      [&m](const session::FlightReport& report) {  // (the control thread: hand it over)
        m.post([&m, report] { m.onFlightEnded(report); });
      });
  m.session->onFlightStarted([&m](const session::FlightReport& r) { m.beginRecording(r); });
  m.session->onFlightClosed([&m](const session::FlightReport& r) { m.endRecording(r); });
  if (m.config.gaze != "browser") {
    m.validation.emplace(m.config.session.fpv_camera.intrinsics);
    pupil::PupilClientConfig eye;
    eye.endpoint = pupil::parsePupilEndpoint(m.config.gaze);
    m.eye = std::make_unique<pupil::PupilClient>(
        eye,
        [&m](const std::vector<pupil::PupilSample>& samples) {
          const double now = pupil::steadyNow();
          for (const pupil::PupilSample& s : samples) {
            // A capture time a little ahead of ours is the offset's error (at most half a round
            // trip): no age.
            const double age = std::max(0.0, now - s.capture_s);
            if (const std::string e = m.session->pushGaze(s.u, s.v, s.confidence, age); !e.empty())
              spdlog::warn("pupil: a gaze sample refused: {}", e);
            m.validation->record(s.u, s.v, s.confidence, s.capture_s);
          }
        },
        [&m](const std::string& line) {
          spdlog::info("{}", line);
          m.session->event("gaze", line);
        });
  }
}

GpaApp::~GpaApp() {
  stop();
  impl_->session.reset();  // its control thread (and the flight-end callback) first
}

void GpaApp::start() {
  Impl& m = *impl_;
  if (m.started) throw std::logic_error("GpaApp::start called twice");
  m.started = true;
  m.server.start();
  m.publishTraining();  // latched: every subscriber gets the status at once
  m.server.publish(m.calibration_channel, wallNowNs(), m.calibration_message);
  m.server.publish(m.static_channel, wallNowNs(), m.static_message);
  if (m.config.autostart) m.session->start();
  if (m.eye) m.eye->start();
  spdlog::info("serving {} on {}:{} (session {}), scenario {}", m.config.api.web_root.string(),
               m.config.api.bind, m.server.port(), m.server.sessionId(),
               m.session->status().scenario);
}

void GpaApp::stop() {
  Impl& m = *impl_;
  if (!m.started || m.stopped) return;
  m.stopped = true;
  if (m.eye) m.eye->stop();  // no more gaze or events for the session
  m.server.stop();           // no more calls come in
  m.worker.close();          // the calls already posted run first
  m.session->stop();
}

unsigned short GpaApp::port() const { return impl_->server.port(); }
const std::string& GpaApp::pilotToken() const { return impl_->config.pilot_token; }
session::Session& GpaApp::session() { return *impl_->session; }
training::Training& GpaApp::training() { return *impl_->training; }
api::ApiServer& GpaApp::api() { return impl_->server; }

}  // namespace gpa::app
