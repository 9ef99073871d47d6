#include <spdlog/spdlog.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/app/app_impl.hpp"
#include "server/onboard/session/flight_controller_messages.hpp"

namespace gpa::app {

using json = nlohmann::json;

void GpaApp::Impl::addSessionServices(const AddService& service) {
  service("start", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            session->start();
            const session::SessionStatus s = session->status();
            if (s.state == session::RunState::kFinished) {
              return reply(false, "flight " + std::to_string(s.flight) + " has ended (" + s.end +
                                      "): reset for a new flight");
            }
            reply(true, okReply("running"));
          });
  service("stop", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            session->stop();
            reply(true, okReply("stopped"));
          });
  service("reset", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            if (std::string e = refuseDuringRun(); !e.empty()) return reply(false, e);
            session->reset();
            if (config.autostart) session->start();
            reply(true, okReply("a new flight of " + session->status().scenario));
          });
  service("select_scenario",
          R"({"type":"object","properties":{"name":{"type":"string"}},"required":["name"]})",
          [this](const api::ClientContext&, const json& j, api::ServiceReply& reply) {
            const auto name = fields::Field(j).find("name");
            if (!name || !name->isString())
              return reply(false, "name: expected a scenario name (a string)");
            const auto known = sim::availableScenarios();
            const std::string n = name->string();
            if (std::string e = refuseDuringRun(); !e.empty()) return reply(false, e);
            if (session->config().flight_controller)
              return reply(false,
                           "the flight controller's frames and geofence are the scenario's it was "
                           "started with (" +
                               session->status().scenario +
                               "): restart gpa-server with --scenario " + n);
            if (std::find(known.begin(), known.end(), n) == known.end()) {
              std::string list;
              for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
              return reply(false, "name: no scenario \"" + n + "\" (" + list + ")");
            }
            session->reset(sim::loadScenario(n));
            if (config.autostart) session->start();
            reply(true, okReply("scenario " + n));
          });
  service("take_pilot",
          R"({"type":"object","properties":{"token":{"type":"string"}},"required":["token"]})",
          [this](const api::ClientContext& client, const json& j, api::ServiceReply& reply) {
            const auto token = fields::Field(j).find("token");
            if (!token || !token->isString())
              return reply(false, "token: expected the pilot token (a string)");
            if (token->string() != config.pilot_token)
              return reply(false, "token: wrong pilot token");
            pilot.take(client.id);
            spdlog::info("connection {} took the pilot role", client.id);
            session->event("pilot",
                           "connection " + std::to_string(client.id) + " took the pilot role");
            reply(true, okReply("you are the pilot"));
          });
  service("release_pilot", kEmptySchema,
          [this](const api::ClientContext& client, const json&, api::ServiceReply& reply) {
            if (!pilot.release(client.id)) return reply(false, "this connection is not the pilot");
            session->event("pilot",
                           "connection " + std::to_string(client.id) + " released the pilot role");
            reply(true, okReply("released"));
          });
  service("save_snapshot", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            const session::Session::Snapshot snap = session->saveSnapshot();
            spdlog::info("replan snapshot: {}", snap.problem.string());
            reply(
                true,
                okReply("saved: gpa-plan " + snap.problem.string() + " reproduces it",
                        {{"problem", snap.problem.string()},
                         {"depth", snap.depth.string()},
                         {"voxels", snap.voxels.string()},
                         {"t", snap.t},
                         {"status", snap.status},
                         {"pieces", snap.pieces.empty() ? json(nullptr) : json::parse(snap.pieces)},
                         {"local_target",
                          {snap.local_target.x(), snap.local_target.y(), snap.local_target.z()}},
                         {"path",
                          [&] {
                            json p = json::array();
                            for (const auto& v : snap.path) p.push_back({v.x(), v.y(), v.z()});
                            return p;
                          }()},
                         {"iterations", snap.iterations},
                         {"searched_legs", snap.searched_legs}}));
          });
  service("status", kEmptySchema,
          [this](const api::ClientContext& client, const json&, api::ServiceReply& reply) {
            const session::SessionStatus s = session->status();
            json out = {{"scenario", s.scenario},
                        {"state", session::toString(s.state)},
                        {"t", s.t},
                        {"flight", s.flight},
                        {"mode", runtime::toString(s.mode)},
                        {"mode_reason", s.mode_reason},
                        {"passed", s.passed},
                        {"resolved", s.resolved},
                        {"total", s.total},
                        {"collisions", s.collisions},
                        {"replans", s.replans},
                        {"overruns", s.overruns},
                        {"video_frames", s.video_frames},
                        {"scenarios", sim::availableScenarios()},
                        {"intent", sim::toString(s.options.intent)},
                        {"perception_aware", s.options.perception_aware},
                        {"time_limit_s",
                         s.options.time_limit_s ? json(*s.options.time_limit_s) : json(nullptr)},
                        {"end", s.end.empty() ? json(nullptr) : json(s.end)}};
            const PilotRole::Holder holder = pilot.holder();
            out["pilot"] = holder.pilot ? json(*holder.pilot) : json(nullptr);
            out["you"] = client.id;
            out["gaze_source"] = holder.gaze_source;
            out["cameras"] = camerasJson(session->config());
            if (const auto& fc = session->config().flight_controller) {
              out["vehicle"] = session::flightControllerValue(fc->status());
              out["vehicle"]["source"] = "mavlink";
            } else {
              out["vehicle"] = {{"source", "sim"}};
            }
            if (eye) {
              const pupil::PupilStatus e = eye->status();
              out["gaze"] = {{"source", "pupil"},
                             {"endpoint", eye->config().endpoint.spec()},
                             {"connected", e.connected},
                             {"version", e.version},
                             {"sub_port", e.sub_port},
                             {"clock_offset_s", numberOrNull(e.offset_s)},
                             {"round_trip_ms",
                              numberOrNull(e.round_trip_s ? std::optional(*e.round_trip_s * 1e3)
                                                          : std::nullopt)},
                             {"samples", e.samples},
                             {"bad_messages", e.bad_messages},
                             {"off_surface", e.off_surface},
                             {"connections", e.connections},
                             {"last_error", e.last_error}};
              std::lock_guard lock(validation_mutex);
              json v = nullptr;
              if (last_validation) {
                v = validationJson(*last_validation);
                v["at_ns"] = last_validation_ns;
              }
              out["gaze"]["validation"] = std::move(v);
            }
            reply(true, okReply(std::string(session::toString(s.state)), out));
          });
}

}  // namespace gpa::app
