#include "server/offline/eval/trial_recording.hpp"

#include <charconv>
#include <fstream>

#include "server/onboard/runtime/runtime_config_io.hpp"
#include "server/onboard/session/messages.hpp"
#include "server/onboard/session/publishers.hpp"

namespace gpa::eval {
namespace {

constexpr std::size_t kNone = ~std::size_t{0};

std::string number(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace

TrialRecording::TrialRecording(const std::filesystem::path& file, const sim::Scenario& scenario,
                               const TrialConfig& config, double desired_speed) {
  using session::Topic;
  channel_.fill(kNone);
  std::vector<record::RecordingChannel> channels;
  auto add = [&](Topic topic, const session::ChannelSchema& schema) {
    record::RecordingChannel c;
    c.topic = session::topicName(topic);
    c.schema_name = schema.name;
    c.schema = schema.schema;
    c.metadata["every_message"] = topic == Topic::kInputDepth ? "false" : "true";
    channel_[static_cast<std::size_t>(topic)] = channels.size();
    channels.push_back(std::move(c));
  };
  add(Topic::kPlanStats, session::planStatsSchema());
  add(Topic::kInputGaze, session::inputGazeSchema());
  add(Topic::kInputThrottle, session::inputThrottleSchema());
  add(Topic::kInputSticks, session::inputSticksSchema());
  add(Topic::kInputDepth, session::rawImageSchema());
  add(Topic::kInputDepthPose, session::poseInFrameSchema());
  add(Topic::kInputVehicle, session::vehicleSampleSchema());
  add(Topic::kOutputSetpoint, session::setpointSchema());
  record::RecordingOptions options;
  options.wait_when_full = true;  // the trial's clock waits for the disk: nothing is dropped
  recording_ = std::make_unique<record::Recording>(file, options, channels);
  mcap::Metadata trial;
  trial.name = "trial";
  trial.metadata = {
      {"program", "gpa-eval"},
      {"scenario", scenario.name},
      {"seed", std::to_string(config.seed)},
      {"operator", sim::toString(config.operator_kind)},
      {"perception_aware", config.visibility ? "true" : "false"},
      {"desired_speed", number(desired_speed)},
      {"time_limit_s", number(config.time_limit_s.value_or(scenario.task.time_limit_s))},
      {"depth_rate_hz", number(config.depth_rate)},
      {"control_rate_hz", number(config.control_rate)},
      {"time", "simulation time: ns from the trial's start"},
  };
  recording_->addMetadata(std::move(trial));
  std::filesystem::path scenario_file = sim::scenarioFile(scenario.name);
  if (!std::filesystem::is_regular_file(scenario_file)) scenario_file = scenario.source;
  if (std::ifstream in(scenario_file, std::ios::binary); in) {
    mcap::Attachment a;
    a.name = "scenario/" + scenario_file.filename().string();
    a.media_type = "application/json";
    a.data.assign(std::istreambuf_iterator<char>(in), {});
    recording_->attach(std::move(a));
  }
  sink_ = [this](Topic topic, std::uint64_t ns, std::string payload) {
    const std::size_t c = channel_[static_cast<std::size_t>(topic)];
    if (c != kNone) recording_->record(c, ns, std::move(payload));
  };
  wanted_ = [this](Topic topic) { return channel_[static_cast<std::size_t>(topic)] != kNone; };
  taps_.sink = &sink_;
  taps_.wanted = &wanted_;
  taps_.epoch_ns = &epoch_ns_;
  taps_.gaze_source = "simulated operator";
}

void TrialRecording::attachFlightConfig(const runtime::Runtime& runtime) {
  mcap::Attachment a;
  a.name = "config/flight.json";
  a.media_type = "application/json";
  a.data = runtime::flightConfigJson(runtime::flightConfigOf(runtime));
  recording_->attach(std::move(a));
}

void TrialRecording::replans(const runtime::Runtime& runtime) {
  const auto& history = runtime.stats().history;
  for (; replans_seen_ < history.size(); ++replans_seen_) {
    const runtime::ReplanRecord& r = history[replans_seen_];
    const bool newest = replans_seen_ + 1 == history.size();
    sink_(session::Topic::kPlanStats, taps_.ns(r.t),
          session::planStatsJson(session::planStatsOf(r, runtime, newest)));
  }
}

std::string TrialRecording::finish(const TrialResult& result) {
  mcap::Metadata m;
  m.name = "result";
  m.metadata = {{"end", result.end},
                {"sim_time_s", number(result.sim_time_s)},
                {"passed", std::to_string(result.metrics.passed)},
                {"total", std::to_string(result.metrics.total)},
                {"collisions", std::to_string(result.metrics.collisions)},
                {"replans", std::to_string(result.stats.replans)},
                {"failures", std::to_string(result.stats.failures)}};
  recording_->addMetadata(std::move(m));
  const record::RecordingStats s = recording_->close();
  if (s.error.empty() && s.dropped > 0)
    return std::to_string(s.dropped) + " messages dropped";  // (cannot happen: it waits for room)
  return s.error;
}

}  // namespace gpa::eval
