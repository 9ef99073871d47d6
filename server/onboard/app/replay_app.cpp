#include "server/onboard/app/replay_app.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "server/onboard/app/service_request.hpp"
#include "server/onboard/replay/player.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;

constexpr const char* kStatusTopic = "/replay/status";
constexpr const char* kEmptySchema = R"({"type":"object","properties":{}})";

std::uint64_t wallNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

std::string replayStatusSchema() {
  return json{{"title", "Where the playback of a recorded flight stands"},
              {"type", "object"},
              {"properties",
               {{"file", {{"type", "string"}}},
                {"playing", {{"type", "boolean"}}},
                {"ended", {{"type", "boolean"}}},
                {"speed", {{"type", "number"}}},
                {"start_ns", {{"type", "integer"}}},
                {"end_ns", {{"type", "integer"}}},
                {"position_ns", {{"type", "integer"}}},
                {"position_s", {{"type", "number"}}},
                {"duration_s", {{"type", "number"}}},
                {"messages", {{"type", "integer"}}},
                {"played", {{"type", "integer"}}},
                {"note", {{"type", "string"}}},
                {"metadata", {{"type", "object"}}}}}}
      .dump();
}

}  // namespace

struct ReplayApp::Impl {
  ReplayAppConfig config;
  replay::Player player;
  api::ApiServer server;
  std::vector<std::uint32_t> channel;  // the API channel of each player channel
  std::uint32_t status_channel = 0;
  json metadata = json::object();
  bool started = false, stopped = false;

  explicit Impl(ReplayAppConfig c)
      : config(std::move(c)), player(config.file), server(config.api) {}

  json statusJson(const replay::PlayerStatus& s) const {
    return {{"file", config.file.filename().string()},
            {"playing", s.playing},
            {"ended", s.ended},
            {"speed", s.speed},
            {"start_ns", s.start_ns},
            {"end_ns", s.end_ns},
            {"position_ns", s.position_ns},
            {"position_s", static_cast<double>(s.position_ns - s.start_ns) / 1e9},
            {"duration_s", static_cast<double>(s.end_ns - s.start_ns) / 1e9},
            {"messages", s.messages},
            {"played", s.played},
            {"note", player.note()},
            {"metadata", metadata}};
  }

  // A service with a JSON object request; body answers "" (ok) or why not.
  void service(const std::string& name, const std::string& request_schema,
               std::function<std::string(const json&)> body) {
    server.addService(
        name, "gpa/" + name, request_schema,
        R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"}}})",
        [this, body](const api::ClientContext&, std::string_view request, api::ServiceReply reply) {
          json j;
          if (const std::string e = parseServiceRequest(request, j); !e.empty())
            return reply(false, e);
          const std::string error = body(j);
          if (!error.empty()) return reply(false, error);
          json out = statusJson(player.status());
          out["ok"] = true;
          out["message"] = "replay of " + config.file.filename().string();
          reply(true, out.dump());
        });
  }
};

ReplayApp::ReplayApp(ReplayAppConfig config) {
  impl_ = std::make_unique<Impl>(std::move(config));
  Impl& m = *impl_;
  for (const mcap::Metadata& md : m.player.metadata()) {
    json fields = json::object();
    for (const auto& [k, v] : md.metadata) fields[k] = v;
    m.metadata[md.name] = fields;
  }
  for (const replay::PlayerChannel& c : m.player.channels()) {
    const std::string schema_name = c.schema.id != 0 ? c.schema.name : "";
    m.channel.push_back(m.server.addChannel(c.channel.topic, c.channel.message_encoding,
                                            schema_name, c.schema.data, c.latched,
                                            c.every_message));
  }
  m.status_channel =
      m.server.addChannel(kStatusTopic, "json", "gpa.ReplayStatus", replayStatusSchema(), true);
  api::ApiHandlers handlers;
  handlers.client_advertise = [](const api::ClientContext&, const api::ClientChannel& ch) {
    return std::optional<api::HandlerStatus>(api::HandlerStatus{
        api::StatusLevel::kError, "this server replays a recorded flight: nobody flies it, so " +
                                      ch.topic + " is not taken"});
  };
  handlers.client_message = [](const api::ClientContext&, const api::ClientChannel& ch,
                               std::string_view) {
    return std::optional<api::HandlerStatus>(api::HandlerStatus{
        api::StatusLevel::kError, "a replay takes no " + ch.topic + ": nobody flies it"});
  };
  m.server.setHandlers(std::move(handlers));
  m.service("replay_status", kEmptySchema, [](const json&) { return std::string(); });
  m.service("replay_play", kEmptySchema, [&m](const json&) {
    m.player.play();
    return std::string();
  });
  m.service("replay_pause", kEmptySchema, [&m](const json&) {
    m.player.pause();
    return std::string();
  });
  m.service(
      "replay_seek",
      R"({"type":"object","properties":{"position_s":{"type":"number"}},"required":["position_s"]})",
      [&m](const json& j) -> std::string {
        const auto it = j.find("position_s");
        if (it == j.end() || !it->is_number())
          return "position_s: expected a number of seconds from the recording's start";
        const double s = it->get<double>();
        const replay::PlayerStatus st = m.player.status();
        const double duration = static_cast<double>(st.end_ns - st.start_ns) / 1e9;
        if (!std::isfinite(s) || s < 0.0 || s > duration)
          return "position_s: " + std::to_string(s) + " lies outside 0 .. " +
                 std::to_string(duration) + " s";
        return m.player.seek(st.start_ns + static_cast<std::uint64_t>(std::llround(s * 1e9)));
      });
  m.service("replay_speed",
            R"({"type":"object","properties":{"speed":{"type":"number"}},"required":["speed"]})",
            [&m](const json& j) -> std::string {
              const auto it = j.find("speed");
              if (it == j.end() || !it->is_number()) return "speed: expected a number (0.25 .. 4)";
              return m.player.setSpeed(it->get<double>());
            });
  m.server.addService(
      "ping", "gpa/ping", kEmptySchema,
      R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"},"server_time_ns":{"type":"integer"}}})",
      [](const api::ClientContext&, std::string_view, api::ServiceReply reply) {
        reply(true, json{{"ok", true}, {"message", "pong"}, {"server_time_ns", wallNs()}}.dump());
      });
  if (const std::string e = m.player.setSpeed(m.config.speed); !e.empty())
    throw std::invalid_argument("--replay-speed: " + e);
}

ReplayApp::~ReplayApp() { stop(); }

void ReplayApp::start() {
  Impl& m = *impl_;
  if (m.started) throw std::logic_error("ReplayApp::start called twice");
  m.started = true;
  m.server.start();
  m.player.start(
      [&m](std::size_t channel, std::uint64_t t, const std::string& payload) {
        m.server.publish(m.channel[channel], t, payload);
      },
      [&m](const replay::PlayerStatus& s) {
        m.server.publish(m.status_channel, wallNs(), m.statusJson(s).dump());
      });
  if (!m.player.note().empty()) spdlog::warn("{}", m.player.note());
  spdlog::info("replaying {} ({} messages, {:.1f} s) on {}:{}", m.config.file.string(),
               m.player.status().messages,
               static_cast<double>(m.player.status().end_ns - m.player.status().start_ns) / 1e9,
               m.config.api.bind, m.server.port());
  if (m.config.autoplay) m.player.play();
}

void ReplayApp::stop() {
  Impl& m = *impl_;
  if (!m.started || m.stopped) return;
  m.stopped = true;
  m.player.stop();
  m.server.stop();
}

unsigned short ReplayApp::port() const { return impl_->server.port(); }
api::ApiServer& ReplayApp::api() { return impl_->server; }

}  // namespace gpa::app
