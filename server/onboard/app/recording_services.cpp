// The flight recordings' part of GpaApp (flight_recordings.hpp): which channels a recording has
// (each published topic, the latched camera calibration and static transform, the training
// status), a recording begun at each flight's start with the session's metadata and files, ended
// with the result when the flight is over, the `recordings` service and the download route
// GET /recordings/download?file=NAME.
#include <spdlog/spdlog.h>

#include <charconv>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hardware/sim/scenario.hpp"
#include "server/files/optimizer_config_io.hpp"
#include "server/onboard/app/app_impl.hpp"

#ifndef GPA_VERSION
#define GPA_VERSION "unknown"
#endif

namespace gpa::app {
namespace {

using json = nlohmann::json;

// ISO 8601 in UTC, to the millisecond.
std::string isoTime(std::uint64_t ns) {
  char out[48];
  std::snprintf(out, sizeof out, "%s.%03uZ", utcText(ns, "%Y-%m-%dT%H:%M:%S").c_str(),
                static_cast<unsigned>((ns / 1'000'000ull) % 1000));
  return out;
}

std::string number(double v) {  // the shortest text that reads back as v
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::optional<std::string> readFile(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) return std::nullopt;
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

void GpaApp::Impl::setUpRecordings(const std::filesystem::path& results_dir) {
  record_channel.fill(kNoChannel);
  if (!config.record) return;
  const std::filesystem::path dir =
      config.record_dir.empty() ? results_dir / "recordings" : config.record_dir;
  recordings =
      std::make_unique<FlightRecordings>(dir, config.recording, [this](const std::string& m) {
        spdlog::info("{}", m);
        if (!stopped) post([this, m] { session->event("recording", m); });
      });
}

void GpaApp::Impl::recordTopic(session::Topic topic, const session::ChannelSchema& schema) {
  if (!recordings) return;
  using session::Topic;
  record::RecordingChannel c;
  c.topic = session::topicName(topic);
  c.schema_name = schema.name;
  c.schema = schema.schema;
  c.keep =
      topic == Topic::kFpvImage ? record::Keep::kDropFirst
      : topic == Topic::kScene || topic == Topic::kFpvAnnotations || topic == Topic::kInputDepth
          ? record::Keep::kDroppable
          : record::Keep::kAlways;
  // One of a kind (never coalesced by the API): a replay serves them so too. So are the samples
  // the runtime consumed: each one counts.
  if (topic == Topic::kSessionEvents || topic == Topic::kPlanStats || topic == Topic::kInputGaze ||
      topic == Topic::kInputThrottle || topic == Topic::kInputSticks ||
      topic == Topic::kInputVehicle || topic == Topic::kOutputSetpoint ||
      topic == Topic::kInputDepthPose)
    c.metadata["every_message"] = "true";
  record_channel[static_cast<std::size_t>(topic)] = recordings->addChannel(std::move(c));
}

void GpaApp::Impl::recordLatched(const std::string& topic, const session::ChannelSchema& schema,
                                 const std::string& message) {
  if (!recordings) return;
  record::RecordingChannel c;
  c.topic = topic;
  c.schema_name = schema.name;
  c.schema = schema.schema;
  recordings->addChannel(std::move(c), message);
}

void GpaApp::Impl::beginRecording(const session::FlightReport& report) {
  if (!recordings) return;
  mcap::Metadata s;
  s.name = "session";
  s.metadata = {
      {"program", "gpa-server"},
      {"version", GPA_VERSION},
      {"scenario", report.scenario},
      {"flight", std::to_string(report.flight)},
      {"started_at", isoTime(report.started_at_ns)},
      {"intent", report.options.intent == sim::OperatorKind::kRc ? "rc" : "gaze"},
      {"perception_aware", report.options.perception_aware ? "true" : "false"},
      {"time_limit_s", report.options.time_limit_s ? number(*report.options.time_limit_s) : ""},
      {"desired_speed", number(report.desired_speed)},
      {"vehicle", config.vehicle.vehicle},
      {"gaze", config.gaze},
      {"fpv", config.cameras.fpv},
      {"depth", config.cameras.depth},
      {"rig", config.cameras.rig.string()},
      {"realtime", config.session.realtime ? "true" : "false"},
      {"control_rate_hz", number(config.session.control_rate)},
      {"depth_rate_hz", number(config.session.depth_rate)},
      {"fpv_rate_hz", number(config.session.fpv_rate)},
      {"seed", std::to_string(config.session.seed)},
  };
  std::vector<mcap::Metadata> metadata = {s};
  const training::TrainingStatus t = training->status();
  if (t.running && t.program && t.current) {
    mcap::Metadata m;
    m.name = "training";
    m.metadata = {{"volunteer", t.program->volunteer},
                  {"consent", t.program->consent},
                  {"phase", t.current->phase},
                  {"index", std::to_string(t.current->index)}};
    metadata.push_back(std::move(m));
  }
  std::vector<mcap::Attachment> attachments;
  auto attach = [&](const std::string& name, const std::string& media_type, std::string data) {
    mcap::Attachment a;
    a.name = name;
    a.media_type = media_type;
    a.create_time = report.started_at_ns;
    a.data = std::move(data);
    attachments.push_back(std::move(a));
  };
  // The scenario by its name, else the file gpa-server was started with (a scenario by path).
  std::filesystem::path scenario_file = sim::scenarioFile(report.scenario);
  if (!std::filesystem::is_regular_file(scenario_file))
    scenario_file = sim::scenarioFile(config.scenario);
  if (const auto text = readFile(scenario_file))
    attach("scenario/" + scenario_file.filename().string(), "application/json", *text);
  else
    spdlog::warn("recording: the scenario file {} is not attached: cannot read it",
                 scenario_file.string());
  attach("config/optimizer.json", "application/json",
         server::optimizerConfigJson(report.flight_config.runtime.planner.optimizer));
  // The whole runtime config and the cameras, as flown: gpa-plan replay re-runs the flight on it.
  attach("config/flight.json", "application/json", runtime::flightConfigJson(report.flight_config));
  if (!config.cameras.rig.empty()) {
    if (const auto text = readFile(config.cameras.rig))
      attach("config/rig/" + config.cameras.rig.filename().string(), "application/json", *text);
  }
  try {
    recordings->begin(report.flight, report.scenario, report.started_at_ns, std::move(metadata),
                      std::move(attachments));
  } catch (const std::exception& e) {
    const std::string m = std::string("this flight is not recorded: ") + e.what();
    spdlog::error("{}", m);
    post([this, m] { session->event("recording", m); });
  }
}

void GpaApp::Impl::endRecording(const session::FlightReport& report) {
  if (!recordings) return;
  mcap::Metadata r;
  r.name = "result";
  r.metadata = {
      {"end", report.end},
      {"sim_time_s", number(report.sim_time_s)},
      {"passed", std::to_string(report.metrics.passed)},
      {"total", std::to_string(report.metrics.total)},
      {"collisions", std::to_string(report.metrics.collisions)},
      {"replans", std::to_string(report.replans)},
      {"failures", std::to_string(report.failures)},
      {"brakes", std::to_string(report.brakes)},
  };
  recordings->end({r});
}

std::optional<std::string> GpaApp::Impl::recordingOf(int flight) const {
  if (!recordings) return std::nullopt;
  for (const RecordingInfo& i : recordings->list())
    if (i.flight == flight) return i.file;
  return std::nullopt;
}

namespace {

json recordingJson(const RecordingInfo& i) {
  json channels = json::object();
  for (const record::ChannelCount& c : i.stats.channels)
    channels[c.topic] = {{"written", c.written}, {"dropped", c.dropped}};
  return {{"file", i.file},
          {"flight", i.flight},
          {"scenario", i.scenario},
          {"started_at_ns", i.started_at_ns},
          {"active", i.active},
          {"complete", i.stats.closed},
          {"bytes", i.stats.bytes},
          {"messages", i.stats.messages},
          {"dropped", i.stats.dropped},
          {"error", i.stats.error},
          {"url", "/recordings/download?file=" + i.file},
          {"channels", channels}};
}

}  // namespace

void GpaApp::Impl::addRecordingServices(const AddService& service) {
  service("recordings", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            if (!recordings)
              return reply(
                  true, okReply("recording is off (--no-record)", {{"recordings", json::array()}}));
            json list = json::array();
            for (const RecordingInfo& i : recordings->list()) list.push_back(recordingJson(i));
            reply(true, okReply(std::to_string(list.size()) + " recordings in " +
                                    recordings->dir().string(),
                                {{"recordings", list}, {"dir", recordings->dir().string()}}));
          });
  server.addHttpRoute("/recordings/download", [this](const api::HttpQuery& q) {
    api::HttpRouteResponse out;
    const auto it = q.find("file");
    if (q.size() != 1 || it == q.end()) {
      out.status = 400;
      out.body = "expected ?file=NAME (a recording the recordings service lists)\n";
      return out;
    }
    const std::optional<std::filesystem::path> path =
        recordings ? recordings->find(it->second) : std::nullopt;
    if (!path) {
      out.status = 404;
      out.body = "no recording named \"" + it->second + "\"\n";
      return out;
    }
    out.content_type = "application/octet-stream";
    out.headers = {{"Content-Disposition", "attachment; filename=\"" + it->second + "\""}};
    out.file = *path;
    return out;
  });
}

}  // namespace gpa::app
