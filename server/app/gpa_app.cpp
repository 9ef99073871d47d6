#include "server/app/gpa_app.hpp"

#include <spdlog/spdlog.h>

#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <stdexcept>
#include <thread>

#include "hardware/json/field_reader.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/session/messages.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;
using api::HandlerStatus;
using api::StatusLevel;

constexpr const char* kGazeTopic = "/operator/gaze";
constexpr const char* kThrottleTopic = "/operator/throttle";
constexpr const char* kSticksTopic = "/operator/sticks";
constexpr const char* kClientTopics = "/operator/gaze, /operator/throttle, /operator/sticks";
constexpr const char* kTrainingTopic = "/training/status";

bool isClientTopic(const std::string& topic) {
  return topic == kGazeTopic || topic == kThrottleTopic || topic == kSticksTopic;
}

std::uint64_t wallNowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

// One tunable setting of the runtime config: where it lives and its range.
struct Tunable {
  const char* name;
  double* (*field)(runtime::RuntimeConfig&);
  double min, max;
};
const std::array<Tunable, 13> kTunables = {{
    {"planner.weights.energy",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.energy; }, 0.0, 1e9},
    {"planner.weights.time",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.time; }, 0.0, 1e9},
    {"planner.weights.feasibility",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.feasibility; }, 0.0, 1e9},
    {"planner.weights.collision",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.collision; }, 0.0, 1e9},
    {"planner.weights.visibility",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.visibility; }, 0.0, 1e9},
    {"planner.weights.uniformity",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.uniformity; }, 0.0, 1e9},
    {"planner.weights.speed",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.weights.speed; }, 0.0, 1e9},
    {"planner.drone_radius",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.drone_radius; }, 0.05, 1.0},
    {"planner.safety_margin",
     [](runtime::RuntimeConfig& c) { return &c.planner.optimizer.safety_margin; }, 0.0, 1.0},
    {"planner.throttle.max_speed",
     [](runtime::RuntimeConfig& c) { return &c.planner.intent.throttle.max_speed; }, 0.1, 5.0},
    {"runtime.stale_input_s", [](runtime::RuntimeConfig& c) { return &c.stale_input_s; }, 0.05,
     5.0},
    {"runtime.plan_deadline_s", [](runtime::RuntimeConfig& c) { return &c.plan_deadline_s; }, 0.1,
     10.0},
    {"runtime.brake_deceleration", [](runtime::RuntimeConfig& c) { return &c.brake_deceleration; },
     0.5, 10.0},
}};

// A number field of a client message: present (unless optional), a finite number, in [lo, hi].
double numberField(const fields::Field& message, const char* key, double lo, double hi,
                   bool required, double fallback) {
  if (!required && !message.has(key)) return fallback;
  return message[key].number(lo, hi);
}

std::string okReply(const std::string& message, json extra = json::object()) {
  extra["ok"] = true;
  extra["message"] = message;
  return extra.dump();
}

// training_begin's request as a program: every field checked, unknown fields refused.
training::Program parseProgram(const fields::Field& j) {
  j.allowOnly({"volunteer", "scenario", "intent", "perception_aware", "practice", "trials",
               "time_limit_s"});
  training::Program p;
  p.volunteer = j["volunteer"].string();
  p.scenario = j["scenario"].string();
  if (!j.has("intent")) j.failAt("intent", "missing required field (gaze or rc)");
  p.intent = j["intent"].oneOf<sim::OperatorKind>(
      {{"gaze", sim::OperatorKind::kGaze}, {"rc", sim::OperatorKind::kRc}});
  p.perception_aware = j.booleanOr("perception_aware", p.perception_aware);
  if (const auto practice = j.find("practice")) p.practice = practice->integer(0, 20);
  if (const auto trials = j.find("trials")) p.trials = trials->integer(0, 20);
  if (const auto t = j.find("time_limit_s"); t && !t->isNull()) {
    if (!t->isNumber()) t->expected("a number of seconds");
    p.time_limit_s = t->number();
  }
  return p;
}

}  // namespace

std::string randomToken() {
  std::random_device rd;
  std::uniform_int_distribution<int> digit(0, 15);
  std::string t;
  for (int i = 0; i < 16; ++i) t.push_back("0123456789abcdef"[digit(rd)]);
  return t;
}

struct GpaApp::Impl {
  GpaAppConfig config;
  api::ApiServer server;
  std::array<std::uint32_t, session::kTopicCount> channel{};
  std::uint32_t training_channel = 0;
  std::uint32_t calibration_channel = 0,
                static_channel = 0;  // latched: published once, at the start
  std::string calibration_message, static_message;
  std::unique_ptr<training::Training> training;
  std::unique_ptr<session::Session> session;

  std::mutex mutex;  // the pilot role and the refusal notices
  std::optional<std::uint64_t> pilot;
  std::string gaze_source = "none";
  std::map<std::pair<std::uint64_t, std::string>, std::chrono::steady_clock::time_point>
      last_refusal;

  // Service calls run here, not on the I/O thread (a reset builds a new flight).
  std::mutex jobs_mutex;
  std::condition_variable jobs_wake;
  std::deque<std::function<void()>> jobs;
  bool jobs_quit = false;
  std::thread worker;
  bool started = false, stopped = false;

  explicit Impl(GpaAppConfig c) : config(std::move(c)), server(config.api) {}

  void post(std::function<void()> job) {
    {
      std::lock_guard lock(jobs_mutex);
      jobs.push_back(std::move(job));
    }
    jobs_wake.notify_one();
  }
  void work() {
    for (;;) {
      std::function<void()> job;
      {
        std::unique_lock lock(jobs_mutex);
        jobs_wake.wait(lock, [&] { return jobs_quit || !jobs.empty(); });
        if (jobs.empty()) return;
        job = std::move(jobs.front());
        jobs.pop_front();
      }
      job();
    }
  }

  // The pilot role for a connection that publishes or advertises: refused (the status) or granted.
  std::optional<HandlerStatus> pilotCheck(const api::ClientContext& client,
                                          const std::string& topic, bool advertising) {
    std::lock_guard lock(mutex);
    if (pilot && *pilot == client.id) return std::nullopt;
    std::string why;
    if (client.token.empty()) {
      why =
          "this connection is an observer (connect with ?token=<pilot token>, or call take_pilot)";
    } else if (client.token != config.pilot_token) {
      why = "wrong pilot token";
    } else if (pilot) {
      why = "the pilot role is held by another connection (call take_pilot to take it over)";
    } else {
      pilot = client.id;
      spdlog::info("connection {} is the pilot", client.id);
      return std::nullopt;
    }
    // Observers are told at most once a second per channel (not for every sample they send).
    if (!advertising) {
      const auto now = std::chrono::steady_clock::now();
      auto& last = last_refusal[{client.id, topic}];
      if (now - last < std::chrono::seconds(1)) return HandlerStatus{StatusLevel::kError, {}};
      last = now;
    }
    spdlog::warn("connection {}: {} refused: {}", client.id, topic, why);
    return HandlerStatus{
        advertising ? StatusLevel::kWarning : StatusLevel::kError,
        topic + (advertising ? ": publishing will be refused: " : ": refused: ") + why};
  }

  std::optional<HandlerStatus> onClientMessage(const api::ClientContext& client,
                                               const api::ClientChannel& channel,
                                               std::string_view payload) {
    const std::string& topic = channel.topic;
    if (!isClientTopic(topic)) {
      return HandlerStatus{StatusLevel::kError,
                           topic + ": not a client channel of this server (" + kClientTopics + ")"};
    }
    if (auto refused = pilotCheck(client, topic, false)) {
      if (refused->message.empty()) return std::nullopt;  // refused, already told this second
      return refused;
    }
    json j;
    try {
      j = json::parse(payload);
    } catch (const json::exception& e) {
      return HandlerStatus{StatusLevel::kError, topic + ": not JSON: " + std::string(e.what())};
    }
    if (!j.is_object())
      return HandlerStatus{StatusLevel::kError, topic + ": expected a JSON object"};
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
          std::lock_guard lock(mutex);
          gaze_source = source.substr(0, 64);
        }
        if (const std::string e = session->pushGaze(u, v, confidence); !e.empty()) return bad(e);
      } else if (topic == kSticksTopic) {
        const double roll = numberField(message, "roll", -1.0, 1.0, true, 0.0);
        const double pitch = numberField(message, "pitch", -1.0, 1.0, true, 0.0);
        const double climb = numberField(message, "climb", -1.0, 1.0, true, 0.0);
        numberField(message, "t", -1e18, 1e18, false, 0.0);
        if (const std::string e = session->pushSticks(roll, pitch, climb); !e.empty())
          return bad(e);
      } else {
        const double value = numberField(message, "value", 0.0, 1.0, true, 0.0);
        numberField(message, "t", -1e18, 1e18, false, 0.0);
        if (const std::string e = session->pushThrottle(value); !e.empty()) return bad(e);
      }
    } catch (const fields::FieldError& e) {
      return bad(e.what());
    }
    return std::nullopt;
  }

  std::vector<api::Parameter> getParameters(const std::vector<std::string>& names) {
    runtime::RuntimeConfig c = session->runtimeConfig();
    std::vector<api::Parameter> out;
    for (const Tunable& t : kTunables) {
      if (!names.empty() && std::find(names.begin(), names.end(), t.name) == names.end()) continue;
      out.push_back({t.name, *t.field(c)});
    }
    return out;
  }

  std::string setParameter(const api::ClientContext& client, const api::Parameter& p) {
    const auto it = std::find_if(kTunables.begin(), kTunables.end(),
                                 [&](const Tunable& t) { return p.name == t.name; });
    if (it == kTunables.end()) return "no such parameter (getParameters lists them)";
    if (!std::holds_alternative<double>(p.value)) return "expected a number";
    const double v = std::get<double>(p.value);
    if (!std::isfinite(v) || v < it->min || v > it->max) {
      return json(v).dump() + " is outside " + json(it->min).dump() + ".." + json(it->max).dump();
    }
    runtime::RuntimeConfig c = session->runtimeConfig();
    *it->field(c) = v;
    if (const std::string e = session->setRuntimeConfig(c); !e.empty()) return e;
    spdlog::info("connection {} set {} = {}", client.id, p.name, v);
    post([this, name = p.name, v] {
      session->event("parameter", name + " = " + json(v).dump() + " (from the next flight: reset)");
    });
    return {};
  }

  // ---- Training
  // ----------------------------------------------------------------------------------

  json trainingStatus() const {
    return json::parse(training::trainingStatusJson(training->status()));
  }
  void publishTraining() {
    server.publish(training_channel, wallNowNs(), training::trainingStatusJson(training->status()));
  }
  void trainingEvent(const std::string& message) {
    spdlog::info("training: {}", message);
    session->event("training", message);
  }
  // Records a run (by `how`: Training::record or abort) and tells: the event, the status channel.
  // A row that could not be appended to the file stays in memory; the error is told, not thrown.
  std::optional<training::ResultRow> recordRun(const session::FlightReport& report, bool aborted,
                                               std::string& note) {
    std::optional<training::ResultRow> row;
    const std::optional<training::Program> program = training->status().program;
    try {
      row = aborted ? training->abort(report) : training->record(report);
    } catch (const std::exception& e) {
      note = e.what();
      spdlog::error("training: {}", note);
      row = training->status().last;
    }
    if (row && program) {
      trainingEvent(training::describe(*row, *program) + (note.empty() ? "" : " (" + note + ")"));
      if (training->status().complete) {
        trainingEvent("program of " + program->volunteer +
                      " complete: " + std::to_string(program->practice) + " practice, " +
                      std::to_string(program->trials) + " trials recorded");
      }
    }
    publishTraining();
    return row;
  }
  // Stops the running run and records it (aborted, unless it had just ended by itself).
  std::optional<training::ResultRow> abortRun(std::string& note) {
    if (!training->running()) return std::nullopt;
    session->stop();
    return recordRun(session->report(), true, note);
  }
  // Session::onFlightEnd, handed over to the worker thread.
  void onFlightEnded(const session::FlightReport& report) {
    if (!training->running() || training->runningFlight() != report.flight) return;
    std::string note;
    recordRun(report, false, note);
  }
  std::string refuseDuringRun() const {
    const training::TrainingStatus t = training->status();
    if (!t.running || !t.current) return {};
    return "a training run (" + t.current->phase + " " + std::to_string(t.current->index) +
           ") is flying: training_abort ends it first";
  }

  void addTrainingServices(
      const std::function<void(const std::string&, const std::string&,
                               std::function<void(const api::ClientContext&, const json&,
                                                  api::ServiceReply&)>)>& service) {
    const std::string empty = R"({"type":"object","properties":{}})";
    service(
        "training_begin",
        R"({"type":"object","properties":{"volunteer":{"type":"string"},"scenario":{"type":"string"},)"
        R"("intent":{"type":"string","enum":["gaze","rc"]},"perception_aware":{"type":"boolean"},)"
        R"("practice":{"type":"integer","minimum":0,"maximum":20},"trials":{"type":"integer","minimum":0,"maximum":20},)"
        R"("time_limit_s":{"type":["number","null"]}},"required":["volunteer","scenario","intent"]})",
        [this](const api::ClientContext&, const json& j, api::ServiceReply& reply) {
          training::Program program;
          try {
            program = parseProgram(fields::Field(j));
          } catch (const fields::FieldError& e) {
            return reply(false, e.what());
          }
          const std::vector<std::string> scenarios = sim::availableScenarios();
          if (std::string e = training::validate(program, scenarios); !e.empty())
            return reply(false, e);
          sim::Scenario scenario =
              sim::loadScenario(program.scenario);  // throws naming the problem
          std::string note;
          if (training->running()) abortRun(note);  // the program it belonged to ends
          if (std::string e = training->begin(program, scenarios); !e.empty())
            return reply(false, e);
          session->setFlightOptions(training::flightOptions(program));
          session->reset(std::move(scenario));
          const std::string what =
              "program of " + program.volunteer + ": " + program.scenario + ", " +
              sim::toString(program.intent) +
              (program.perception_aware ? ", perception-aware" : ", perception-unaware") + ", " +
              std::to_string(program.practice) + " practice, " + std::to_string(program.trials) +
              " trials";
          trainingEvent(what);
          publishTraining();
          reply(true, okReply(what, trainingStatus()));
        });
    service("training_next", empty,
            [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
              const training::TrainingStatus t = training->status();
              if (!t.active) return reply(false, "no training program (training_begin first)");
              if (t.running) return reply(false, refuseDuringRun());
              if (!t.next)
                return reply(false,
                             "the program is complete: training_end, or training_begin a new one");
              sim::Scenario scenario = sim::loadScenario(t.program->scenario);
              session->setFlightOptions(training::flightOptions(*t.program));
              session->reset(std::move(scenario));
              if (std::string e = training->startRun(session->status().flight, wallNowNs());
                  !e.empty())
                return reply(false, e);
              session->start();
              const int of = t.next->phase == "practice" ? t.program->practice : t.program->trials;
              const std::string what = t.next->phase + " " + std::to_string(t.next->index) +
                                       " of " + std::to_string(of) + " started";
              trainingEvent(what);
              publishTraining();
              reply(true, okReply(what, trainingStatus()));
            });
    service(
        "training_abort", empty,
        [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
          if (!training->running()) return reply(false, "no training run is flying");
          std::string note;
          const std::optional<training::ResultRow> row = abortRun(note);
          std::string what =
              row ? std::string(row->end == "aborted" ? "aborted: " : "it had ended by itself: ") +
                        row->phase + " " + std::to_string(row->index) + " recorded as " + row->end
                  : "aborted";
          if (!note.empty()) what += " (" + note + ")";
          reply(true, okReply(what, trainingStatus()));
        });
    service("training_end", empty,
            [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
              const training::TrainingStatus t = training->status();
              if (!t.active) return reply(false, "no training program (training_begin first)");
              std::string note;
              abortRun(note);
              const training::TrainingStatus done = training->status();
              training->end();
              session->setFlightOptions(
                  session::FlightOptions{});  // the next flights as without a program
              const std::string message = "program of " + t.program->volunteer + " ended (" +
                                          std::to_string(done.practice_done) + " practice, " +
                                          std::to_string(done.trials_done) + " trials recorded)" +
                                          (note.empty() ? "" : " (" + note + ")");
              trainingEvent(message);
              publishTraining();
              reply(true, okReply(message, trainingStatus()));
            });
    service("training_status", empty,
            [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
              const training::TrainingStatus t = training->status();
              const std::string what = !t.active    ? "no program"
                                       : t.running  ? "running"
                                       : t.complete ? "complete"
                                                    : "waiting for training_next";
              reply(true, okReply(what, trainingStatus()));
            });
    service("training_results", R"({"type":"object","properties":{"volunteer":{"type":"string"}}})",
            [this](const api::ClientContext&, const json& j, api::ServiceReply& reply) {
              std::string volunteer;
              try {
                const fields::Field request(j);
                request.allowOnly({"volunteer"});
                if (const auto v = request.find("volunteer"); v && !v->isNull()) {
                  volunteer = v->string();
                  if (std::string e = training::validateVolunteer(volunteer); !e.empty())
                    return reply(false, e);
                }
              } catch (const fields::FieldError& e) {
                return reply(false, e.what());
              }
              const std::vector<training::ResultRow> rows = training->rows(volunteer);
              json list = json::array();
              for (const training::ResultRow& r : rows)
                list.push_back(json::parse(training::resultRowJson(r)));
              reply(true,
                    okReply(std::to_string(rows.size()) + " rows",
                            {{"rows", list},
                             {"summary",
                              json::parse(training::summaryJson(training->summary(volunteer)))},
                             {"csv", training::resultsCsv(rows)}}));
            });
  }

  api::HttpRouteResponse resultsCsvRoute(const api::HttpQuery& query) {
    std::string volunteer;
    for (const auto& [name, value] : query) {
      if (name != "volunteer")
        return {400,
                "text/plain; charset=utf-8",
                {},
                "unknown query parameter \"" + name + "\" (volunteer)\n"};
    }
    if (const auto it = query.find("volunteer"); it != query.end()) {
      volunteer = it->second;
      if (std::string e = training::validateVolunteer(volunteer); !e.empty())
        return {400, "text/plain; charset=utf-8", {}, e + "\n"};
    }
    return {200,
            "text/csv; charset=utf-8",
            {{"Content-Disposition", "attachment; filename=\"gpa-training-results.csv\""}},
            training->csv(volunteer)};
  }

  void addServices() {
    auto service = [&](const std::string& name, const std::string& request_schema,
                       std::function<void(const api::ClientContext&, const json&,
                                          api::ServiceReply&)>
                           body) {
      server.addService(
          name, "gpa/" + name, request_schema,
          R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"}}})",
          [this, name, body](const api::ClientContext& client, std::string_view request,
                             api::ServiceReply reply) {
            json j = json::object();
            if (!request.empty()) {
              try {
                j = json::parse(request);
              } catch (const json::exception& e) {
                return reply(false, "request: not JSON: " + std::string(e.what()));
              }
              if (!j.is_object()) return reply(false, "request: expected a JSON object");
            }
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
    const std::string empty = R"({"type":"object","properties":{}})";
    service("start", empty,
            [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
              session->start();
              const session::SessionStatus s = session->status();
              if (s.state == session::RunState::kFinished) {
                return reply(false, "flight " + std::to_string(s.flight) + " has ended (" + s.end +
                                        "): reset for a new flight");
              }
              reply(true, okReply("running"));
            });
    service("stop", empty,
            [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
              session->stop();
              reply(true, okReply("stopped"));
            });
    service("reset", empty,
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
              {
                std::lock_guard lock(mutex);
                pilot = client.id;
              }
              spdlog::info("connection {} took the pilot role", client.id);
              session->event("pilot",
                             "connection " + std::to_string(client.id) + " took the pilot role");
              reply(true, okReply("you are the pilot"));
            });
    service("release_pilot", empty,
            [this](const api::ClientContext& client, const json&, api::ServiceReply& reply) {
              {
                std::lock_guard lock(mutex);
                if (!pilot || *pilot != client.id)
                  return reply(false, "this connection is not the pilot");
                pilot.reset();
              }
              session->event(
                  "pilot", "connection " + std::to_string(client.id) + " released the pilot role");
              reply(true, okReply("released"));
            });
    service(
        "save_snapshot", empty,
        [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
          const session::Session::Snapshot snap = session->saveSnapshot();
          spdlog::info("replan snapshot: {}", snap.problem.string());
          reply(true,
                okReply("saved: gpa-plan " + snap.problem.string() + " reproduces it",
                        {{"problem", snap.problem.string()},
                         {"depth", snap.depth.string()},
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
    service("status", empty,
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
              {
                std::lock_guard lock(mutex);
                out["pilot"] = pilot ? json(*pilot) : json(nullptr);
                out["you"] = client.id;
                out["gaze_source"] = gaze_source;
              }
              reply(true, okReply(std::string(session::toString(s.state)), out));
            });
    addTrainingServices(service);
    // ping answers on the I/O thread at once (the console estimates the clock offset and the
    // round trip from it): not queued behind a reset on the worker.
    server.addService(
        "ping", "gpa/ping", empty,
        R"({"type":"object","properties":{"ok":{"type":"boolean"},"message":{"type":"string"},"server_time_ns":{"type":"integer"}}})",
        [](const api::ClientContext&, std::string_view request, api::ServiceReply reply) {
          if (!request.empty()) {
            try {
              if (!json::parse(request).is_object())
                return reply(false, "request: expected a JSON object");
            } catch (const json::exception& e) {
              return reply(false, "request: not JSON: " + std::string(e.what()));
            }
          }
          reply(true, okReply("pong", {{"server_time_ns", wallNowNs()}}));
        });
  }
};

GpaApp::GpaApp(GpaAppConfig config) {
  if (config.pilot_token.empty()) config.pilot_token = randomToken();
  sim::Scenario scenario =
      sim::loadScenario(config.scenario);  // throws naming the scenario or file
  impl_ = std::make_unique<Impl>(std::move(config));
  Impl& m = *impl_;
  using session::Topic;
  auto add = [&](Topic topic, const session::ChannelSchema& schema) {
    m.channel[static_cast<std::size_t>(topic)] =
        m.server.addChannel(session::topicName(topic), "json", schema.name, schema.schema);
  };
  add(Topic::kVehicleState, session::vehicleStateSchema());
  add(Topic::kTf, session::frameTransformSchema());
  add(Topic::kFpvImage, session::compressedImageSchema());
  add(Topic::kFpvAnnotations, session::imageAnnotationsSchema());
  add(Topic::kScene, session::sceneUpdateSchema());
  add(Topic::kPlanStats, session::planStatsSchema());
  add(Topic::kSessionMetrics, session::sessionMetricsSchema());
  add(Topic::kSessionEvents, session::sessionEventsSchema());
  m.training_channel = m.server.addChannel(kTrainingTopic, "json", "gpa.TrainingStatus",
                                           training::trainingStatusSchema(), true);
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
  }
  m.training = std::make_unique<training::Training>(
      m.config.results_dir.empty() ? std::filesystem::temp_directory_path() / "gpa-training"
                                   : m.config.results_dir);
  for (const std::string& w : m.training->loadWarnings()) spdlog::warn("{}", w);
  m.server.addHttpRoute("/training/results.csv",
                        [&m](const api::HttpQuery& q) { return m.resultsCsvRoute(q); });

  api::ApiHandlers handlers;
  handlers.client_message = [&m](const api::ClientContext& c, const api::ClientChannel& ch,
                                 std::string_view payload) {
    return m.onClientMessage(c, ch, payload);
  };
  handlers.client_advertise = [&m](const api::ClientContext& c,
                                   const api::ClientChannel& ch) -> std::optional<HandlerStatus> {
    if (!isClientTopic(ch.topic)) {
      return HandlerStatus{StatusLevel::kError, "advertise: " + ch.topic +
                                                    ": not a client channel of this server (" +
                                                    kClientTopics + ")"};
    }
    return m.pilotCheck(c, ch.topic, true);
  };
  handlers.client_closed = [&m](const api::ClientContext& c) {
    std::lock_guard lock(m.mutex);
    for (auto it = m.last_refusal.begin(); it != m.last_refusal.end();) {
      it = it->first.first == c.id ? m.last_refusal.erase(it) : std::next(it);
    }
    if (m.pilot && *m.pilot == c.id) {
      m.pilot.reset();
      spdlog::info("connection {} (the pilot) closed: the pilot role is free", c.id);
    }
  };
  handlers.get_parameters = [&m](const std::vector<std::string>& names) {
    return m.getParameters(names);
  };
  handlers.set_parameter = [&m](const api::ClientContext& c, const api::Parameter& p) {
    return m.setParameter(c, p);
  };
  m.server.setHandlers(std::move(handlers));
  m.addServices();

  auto* server = &m.server;
  auto channels = m.channel;
  m.session = std::make_unique<session::Session>(
      m.config.session, std::move(scenario),
      [server, channels](Topic topic, std::uint64_t ns, std::string payload) {
        server->publish(channels[static_cast<std::size_t>(topic)], ns, std::move(payload));
      },
      [server, channels](Topic topic) {
        return server->subscriberCount(channels[static_cast<std::size_t>(topic)]) > 0;
      });
  m.session->onFlightEnd(
      [&m](const session::FlightReport& report) {  // (the control thread: hand it over)
        m.post([&m, report] { m.onFlightEnded(report); });
      });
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
  m.worker = std::thread([&m] { m.work(); });
  m.publishTraining();  // latched: every subscriber gets the status at once
  m.server.publish(m.calibration_channel, wallNowNs(), m.calibration_message);
  m.server.publish(m.static_channel, wallNowNs(), m.static_message);
  if (m.config.autostart) m.session->start();
  spdlog::info("serving {} on {}:{} (session {}), scenario {}", m.config.api.web_root.string(),
               m.config.api.bind, m.server.port(), m.server.sessionId(),
               m.session->status().scenario);
}

void GpaApp::stop() {
  Impl& m = *impl_;
  if (!m.started || m.stopped) return;
  m.stopped = true;
  m.server.stop();  // no more calls come in
  {
    std::lock_guard lock(m.jobs_mutex);
    m.jobs_quit = true;
  }
  m.jobs_wake.notify_all();
  if (m.worker.joinable()) m.worker.join();
  m.session->stop();
}

unsigned short GpaApp::port() const { return impl_->server.port(); }
const std::string& GpaApp::pilotToken() const { return impl_->config.pilot_token; }
session::Session& GpaApp::session() { return *impl_->session; }
training::Training& GpaApp::training() { return *impl_->training; }
api::ApiServer& GpaApp::api() { return impl_->server; }

}  // namespace gpa::app
