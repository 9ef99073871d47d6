#include "server/onboard/app/pilot_role.hpp"

#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;
using api::HandlerStatus;
using api::StatusLevel;

constexpr const char* kGazeTopic = "/operator/gaze";
constexpr const char* kThrottleTopic = "/operator/throttle";
constexpr const char* kSticksTopic = "/operator/sticks";
constexpr const char* kClientTopics = "/operator/gaze, /operator/throttle, /operator/sticks";

bool isClientTopic(const std::string& topic) {
  return topic == kGazeTopic || topic == kThrottleTopic || topic == kSticksTopic;
}

// A number field of a client message: present (unless optional), a finite number, in [lo, hi].
double numberField(const fields::Field& message, const char* key, double lo, double hi,
                   bool required, double fallback) {
  if (!required && !message.has(key)) return fallback;
  return message[key].number(lo, hi);
}

}  // namespace

PilotRole::PilotRole(std::string token, std::string device_gaze)
    : token_(std::move(token)), device_gaze_(std::move(device_gaze)) {
  if (!device_gaze_.empty()) gaze_source_ = device_gaze_;
}

bool PilotRole::toldRecently(std::uint64_t client, const std::string& topic) {
  const auto now = std::chrono::steady_clock::now();
  auto& last = last_refusal_[{client, topic}];
  if (now - last < std::chrono::seconds(1)) return true;
  last = now;
  return false;
}

std::optional<HandlerStatus> PilotRole::check(const api::ClientContext& client,
                                              const std::string& topic, bool advertising) {
  std::lock_guard lock(mutex_);
  if (pilot_ && *pilot_ == client.id) return std::nullopt;
  std::string why;
  if (client.token.empty()) {
    why = "this connection is an observer (connect with ?token=<pilot token>, or call take_pilot)";
  } else if (client.token != token_) {
    why = "wrong pilot token";
  } else if (pilot_) {
    why = "the pilot role is held by another connection (call take_pilot to take it over)";
  } else {
    pilot_ = client.id;
    spdlog::info("connection {} is the pilot", client.id);
    return std::nullopt;
  }
  // Observers are told at most once a second per channel (not for every sample they send).
  if (!advertising && toldRecently(client.id, topic)) return HandlerStatus{StatusLevel::kError, {}};
  spdlog::warn("connection {}: {} refused: {}", client.id, topic, why);
  return HandlerStatus{
      advertising ? StatusLevel::kWarning : StatusLevel::kError,
      topic + (advertising ? ": publishing will be refused: " : ": refused: ") + why};
}

std::optional<HandlerStatus> PilotRole::onMessage(session::Session& session,
                                                  const api::ClientContext& client,
                                                  const api::ClientChannel& channel,
                                                  std::string_view payload) {
  const std::string& topic = channel.topic;
  if (!isClientTopic(topic)) {
    return HandlerStatus{StatusLevel::kError,
                         topic + ": not a client channel of this server (" + kClientTopics + ")"};
  }
  if (auto refused = check(client, topic, false)) {
    if (refused->message.empty()) return std::nullopt;  // refused, already told this second
    return refused;
  }
  if (topic == kGazeTopic && !device_gaze_.empty()) {
    std::lock_guard lock(mutex_);
    if (toldRecently(client.id, topic)) return std::nullopt;
    return HandlerStatus{StatusLevel::kError, topic + ": refused: the gaze comes from the " +
                                                  device_gaze_ +
                                                  " eye tracker (gpa-server --gaze)"};
  }
  json j;
  try {
    j = json::parse(payload);
  } catch (const json::exception& e) {
    return HandlerStatus{StatusLevel::kError, topic + ": not JSON: " + std::string(e.what())};
  }
  if (!j.is_object()) return HandlerStatus{StatusLevel::kError, topic + ": expected a JSON object"};
  auto bad = [&](const std::string& what) {
    return HandlerStatus{StatusLevel::kError, topic + ": " + what};
  };
  const fields::Field message(j);
  try {
    if (topic == kGazeTopic) {
      const double u = numberField(message, "u", 0.0, 1.0, true, 0.0);
      const double v = numberField(message, "v", 0.0, 1.0, true, 0.0);
      const double confidence = numberField(message, "confidence", 0.0, 1.0, false, 1.0);
      numberField(message, "t", -1e18, 1e18, false, 0.0);
      if (const auto s = message.find("source")) {
        const std::string source = s->string();
        std::lock_guard lock(mutex_);
        gaze_source_ = source.substr(0, 64);
      }
      if (const std::string e = session.pushGaze(u, v, confidence); !e.empty()) return bad(e);
    } else if (topic == kSticksTopic) {
      const double roll = numberField(message, "roll", -1.0, 1.0, true, 0.0);
      const double pitch = numberField(message, "pitch", -1.0, 1.0, true, 0.0);
      const double climb = numberField(message, "climb", -1.0, 1.0, true, 0.0);
      numberField(message, "t", -1e18, 1e18, false, 0.0);
      if (const std::string e = session.pushSticks(roll, pitch, climb); !e.empty()) return bad(e);
    } else {
      const double value = numberField(message, "value", 0.0, 1.0, true, 0.0);
      numberField(message, "t", -1e18, 1e18, false, 0.0);
      if (const std::string e = session.pushThrottle(value); !e.empty()) return bad(e);
    }
  } catch (const fields::FieldError& e) {
    return bad(e.what());
  }
  return std::nullopt;
}

std::optional<HandlerStatus> PilotRole::onAdvertise(const api::ClientContext& client,
                                                    const api::ClientChannel& channel) {
  if (!isClientTopic(channel.topic)) {
    return HandlerStatus{StatusLevel::kError, "advertise: " + channel.topic +
                                                  ": not a client channel of this server (" +
                                                  kClientTopics + ")"};
  }
  return check(client, channel.topic, true);
}

void PilotRole::take(std::uint64_t client) {
  std::lock_guard lock(mutex_);
  pilot_ = client;
}

bool PilotRole::release(std::uint64_t client) {
  std::lock_guard lock(mutex_);
  if (!pilot_ || *pilot_ != client) return false;
  pilot_.reset();
  return true;
}

void PilotRole::closed(std::uint64_t client) {
  std::lock_guard lock(mutex_);
  for (auto it = last_refusal_.begin(); it != last_refusal_.end();) {
    it = it->first.first == client ? last_refusal_.erase(it) : std::next(it);
  }
  if (pilot_ && *pilot_ == client) {
    pilot_.reset();
    spdlog::info("connection {} (the pilot) closed: the pilot role is free", client);
  }
}

PilotRole::Holder PilotRole::holder() const {
  std::lock_guard lock(mutex_);
  return {pilot_, gaze_source_};
}

}  // namespace gpa::app
