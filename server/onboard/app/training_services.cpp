#include <spdlog/spdlog.h>

#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/onboard/app/app_impl.hpp"

namespace gpa::app {
namespace {

using json = nlohmann::json;

// training_begin's request as a program: every field checked, unknown fields refused.
training::Program parseProgram(const fields::Field& j) {
  j.allowOnly({"volunteer", "scenario", "intent", "perception_aware", "practice", "trials",
               "time_limit_s", "consent"});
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
  if (const auto consent = j.find("consent")) p.consent = consent->string();
  return p;
}

}  // namespace

json GpaApp::Impl::trainingStatus() const {
  return json::parse(training::trainingStatusJson(training->status()));
}
void GpaApp::Impl::publishTraining() {
  const std::string message = training::trainingStatusJson(training->status());
  const std::uint64_t now = wallNowNs();
  if (recordings && training_record_channel != kNoChannel)
    recordings->record(training_record_channel, now, message);
  server.publish(training_channel, now, message);
}
void GpaApp::Impl::trainingEvent(const std::string& message) {
  spdlog::info("training: {}", message);
  session->event("training", message);
}
std::optional<training::ResultRow> GpaApp::Impl::recordRun(const session::FlightReport& report,
                                                           bool aborted, std::string& note) {
  std::optional<training::ResultRow> row;
  const std::optional<training::Program> program = training->status().program;
  try {
    const std::string recording = recordingOf(report.flight).value_or("");
    row = aborted ? training->abort(report, recording) : training->record(report, recording);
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
std::optional<training::ResultRow> GpaApp::Impl::abortRun(std::string& note) {
  if (!training->running()) return std::nullopt;
  session->stop();
  return recordRun(session->report(), true, note);
}
void GpaApp::Impl::onFlightEnded(const session::FlightReport& report) {
  if (!training->running() || training->runningFlight() != report.flight) return;
  std::string note;
  recordRun(report, false, note);
}
std::string GpaApp::Impl::refuseDuringRun() const {
  const training::TrainingStatus t = training->status();
  if (!t.running || !t.current) return {};
  return "a training run (" + t.current->phase + " " + std::to_string(t.current->index) +
         ") is flying: training_abort ends it first";
}

void GpaApp::Impl::addTrainingServices(const AddService& service) {
  service(
      "training_begin",
      R"({"type":"object","properties":{"volunteer":{"type":"string"},"scenario":{"type":"string"},)"
      R"("intent":{"type":"string","enum":["gaze","rc"]},"perception_aware":{"type":"boolean"},)"
      R"("practice":{"type":"integer","minimum":0,"maximum":20},"trials":{"type":"integer","minimum":0,"maximum":20},)"
      R"("time_limit_s":{"type":["number","null"]},"consent":{"type":"string"}},"required":["volunteer","scenario","intent"]})",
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
        sim::Scenario scenario = sim::loadScenario(program.scenario);  // throws naming the problem
        std::string note;
        if (training->running()) abortRun(note);  // the program it belonged to ends
        if (std::string e = training->begin(program, scenarios); !e.empty()) return reply(false, e);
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
  service(
      "training_next", kEmptySchema,
      [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
        const training::TrainingStatus t = training->status();
        if (!t.active) return reply(false, "no training program (training_begin first)");
        if (t.running) return reply(false, refuseDuringRun());
        if (!t.next)
          return reply(false, "the program is complete: training_end, or training_begin a new one");
        sim::Scenario scenario = sim::loadScenario(t.program->scenario);
        session->setFlightOptions(training::flightOptions(*t.program));
        session->reset(std::move(scenario));
        if (std::string e = training->startRun(session->status().flight, wallNowNs()); !e.empty())
          return reply(false, e);
        session->start();
        const int of = t.next->phase == "practice" ? t.program->practice : t.program->trials;
        const std::string what = t.next->phase + " " + std::to_string(t.next->index) + " of " +
                                 std::to_string(of) + " started";
        trainingEvent(what);
        publishTraining();
        reply(true, okReply(what, trainingStatus()));
      });
  service(
      "training_abort", kEmptySchema,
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
  service("training_end", kEmptySchema,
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
  service("training_status", kEmptySchema,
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
            reply(true, okReply(std::to_string(rows.size()) + " rows",
                                {{"rows", list},
                                 {"summary",
                                  json::parse(training::summaryJson(training->summary(volunteer)))},
                                 {"csv", training::resultsCsv(rows)}}));
          });
}

api::HttpRouteResponse GpaApp::Impl::resultsCsvRoute(const api::HttpQuery& query) {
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

}  // namespace gpa::app
