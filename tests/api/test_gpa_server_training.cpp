// gpa-server's volunteer training over the protocol (server/onboard/app + server/onboard/training),
// in process on an ephemeral loopback port, with the protocol client written from Foxglove's spec:
// bad training_begin requests each get an error naming the field while the server goes on; a begin
// / next / abort / results round trip with /training/status (latched: a new subscriber hears it at
// once), the refusals in between, the results as rows, summary and CSV, and the CSV over HTTP with
// its headers; a run that reaches its time limit is recorded by itself; ping; the RC sticks
// channel. (A run flown to the end of the course is in test_gpa_server_live.cpp.)
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/foxglove_client.hpp"

namespace gpa::app {
namespace {

using nlohmann::json;
using test::FoxgloveClient;

constexpr const char* kToken = "training-token";

std::filesystem::path freshDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() /
                 ("gpa_app_training_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}

class TrainingApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GpaAppConfig c;
    c.api.port = 0;
    c.api.web_root = freshDir("web");
    std::filesystem::create_directories(c.api.web_root);
    std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
    c.pilot_token = kToken;
    c.scenario = "racing";
    results_ =
        freshDir(std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    c.results_dir = results_;
    app_.emplace(c);
    app_->start();
  }
  void TearDown() override { app_->stop(); }

  // The next /training/status message (its JSON).
  static std::optional<json> nextTrainingStatus(
      FoxgloveClient& c, std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    const auto in = c.untilTopic("/training/status", timeout);
    if (!in) return std::nullopt;
    return json::parse(in->payload);
  }

  std::filesystem::path results_;
  std::optional<GpaApp> app_;
};

TEST_F(TrainingApiTest, BadTrainingRequestsGetErrorsNamingTheFieldAndTheServerGoesOn) {
  FoxgloveClient c(app_->port());
  ASSERT_EQ(c.services.count("training_begin"), 1u);
  const json good = {{"volunteer", "vol-1"},
                     {"scenario", "racing"},
                     {"intent", "gaze"},
                     {"perception_aware", true}};
  auto with = [&](const char* key, json value) {
    json j = good;
    if (value.is_discarded()) {
      j.erase(key);
    } else {
      j[key] = value;
    }
    return j.dump();
  };
  const json missing = json(json::value_t::discarded);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {with("volunteer", "bad id!"),
       "training_begin: volunteer: ' ' is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)"},
      {with("volunteer", std::string(65, 'v')),
       "training_begin: volunteer: 65 characters, at most 64"},
      {with("volunteer", ""), "training_begin: volunteer: must not be empty"},
      {with("volunteer", 7), "training_begin: volunteer: expected a string, got 7"},
      {with("volunteer", missing), "training_begin: volunteer: missing required field"},
      {with("scenario", "moon"),
       "training_begin: scenario: no scenario \"moon\" (forest, indoor, maze, outdoor, racing)"},
      {with("scenario", missing), "training_begin: scenario: missing required field"},
      {with("intent", "eyes"), "training_begin: intent: \"eyes\" is not one of gaze, rc"},
      {with("intent", missing), "training_begin: intent: missing required field (gaze or rc)"},
      {with("perception_aware", "yes"),
       "training_begin: perception_aware: expected true or false, got \"yes\""},
      {with("practice", -1), "training_begin: practice: -1 is outside 0..20"},
      {with("trials", 21), "training_begin: trials: 21 is outside 0..20"},
      {with("practice", 1.5), "training_begin: practice: expected an integer, got 1.5"},
      {json{{"volunteer", "v"},
            {"scenario", "racing"},
            {"intent", "rc"},
            {"practice", 0},
            {"trials", 0}}
           .dump(),
       "training_begin: practice and trials: both 0, there is nothing to fly"},
      {with("time_limit_s", -3),
       "training_begin: time_limit_s: must be a positive number of seconds"},
      {with("time_limit_s", "long"),
       "training_begin: time_limit_s: expected a number of seconds, got \"long\""},
      {with("trial", 2),
       "training_begin: trial: unknown field (volunteer, scenario, intent, perception_aware, "
       "practice, trials, time_limit_s, consent)"},
      {"{volunteer", "training_begin: request: not JSON"},
      {"[1]", "training_begin: request: expected a JSON object"},
  };
  for (const auto& [request, expected] : cases) {
    SCOPED_TRACE(request);
    const auto r = c.call("training_begin", request);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.error.rfind(expected, 0), 0u) << r.error;
  }
  const std::vector<std::tuple<std::string, std::string, std::string>> others = {
      {"training_next", "{}", "training_next: no training program (training_begin first)"},
      {"training_abort", "{}", "training_abort: no training run is flying"},
      {"training_end", "{}", "training_end: no training program (training_begin first)"},
      {"training_results", R"({"volunteer":"a b"})",
       "training_results: volunteer: ' ' is not allowed"},
      {"training_results", R"({"volunteer":3})",
       "training_results: volunteer: expected a string, got 3"},
      {"training_results", R"({"who":"x"})", "training_results: who: unknown field (volunteer)"},
  };
  for (const auto& [service, request, expected] : others) {
    SCOPED_TRACE(service + " " + request);
    const auto r = c.call(service, request);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(r.error.rfind(expected, 0), 0u) << r.error;
  }
  // Nothing began, and the flight runs on as before.
  const auto status = c.call("training_status");
  ASSERT_TRUE(status.ok) << status.error;
  EXPECT_EQ(status.response["active"], false);
  EXPECT_TRUE(status.response["program"].is_null());
  EXPECT_TRUE(status.response["next"].is_null());
  EXPECT_TRUE(status.response["last"].is_null());
  const auto s = c.call("status");
  ASSERT_TRUE(s.ok);
  EXPECT_EQ(s.response["scenario"], "racing");
  EXPECT_EQ(s.response["state"], "running");
  EXPECT_EQ(s.response["intent"], "gaze");
}

TEST_F(TrainingApiTest, BeginNextAbortResultsRoundTripWithTheStatusChannelAndTheCsvOverHttp) {
  FoxgloveClient c(app_->port());
  ASSERT_EQ(c.channels.count("/training/status"), 1u);
  EXPECT_EQ(c.channels["/training/status"]["schemaName"], "gpa.TrainingStatus");
  EXPECT_TRUE(json::parse(c.channels["/training/status"]["schema"].get<std::string>()).is_object());
  FoxgloveClient watcher(app_->port());  // (c's calls skip what arrives before their answers)
  watcher.subscribe("/training/status");
  const auto initial = nextTrainingStatus(watcher);  // latched: at once, before any change
  ASSERT_TRUE(initial);
  EXPECT_EQ((*initial)["active"], false);

  const auto begun = c.call("training_begin", json{{"volunteer", "api-vol"},
                                                   {"scenario", "indoor"},
                                                   {"intent", "rc"},
                                                   {"perception_aware", false},
                                                   {"practice", 1},
                                                   {"trials", 1},
                                                   {"time_limit_s", 60}}
                                                  .dump());
  ASSERT_TRUE(begun.ok) << begun.error;
  const json& b = begun.response;
  EXPECT_EQ(b["ok"], true);
  EXPECT_EQ(b["active"], true);
  EXPECT_EQ(
      b["program"],
      json::parse(
          R"({"volunteer":"api-vol","scenario":"indoor","intent":"rc","perception_aware":false,
                                          "practice":1,"trials":1,"time_limit_s":60.0,"consent":""})"));
  EXPECT_EQ(b["running"], false);
  EXPECT_EQ(b["complete"], false);
  EXPECT_EQ(b["next"], json::parse(R"({"phase":"practice","index":1})"));
  EXPECT_TRUE(b["phase"].is_null());
  EXPECT_EQ(b["practice_done"], 0);
  EXPECT_EQ(b["trials_done"], 0);
  // The session: the program's scenario with its options, at the start, not running.
  auto status = c.call("status");
  ASSERT_TRUE(status.ok);
  EXPECT_EQ(status.response["scenario"], "indoor");
  EXPECT_EQ(status.response["state"], "ready");
  EXPECT_EQ(status.response["intent"], "rc");
  EXPECT_EQ(status.response["perception_aware"], false);
  EXPECT_EQ(status.response["time_limit_s"], 60.0);
  std::optional<json> heard;
  for (int i = 0; i < 5 && !(heard && (*heard)["active"] == true); ++i)
    heard = nextTrainingStatus(watcher);
  ASSERT_TRUE(heard);
  EXPECT_EQ((*heard)["active"], true);
  EXPECT_EQ((*heard)["program"],
            b["program"]);  // the channel carries the training_status reply's fields

  const auto next = c.call("training_next");
  ASSERT_TRUE(next.ok) << next.error;
  EXPECT_EQ(next.response["message"], "practice 1 of 1 started");
  EXPECT_EQ(next.response["running"], true);
  EXPECT_EQ(next.response["phase"], "practice");
  EXPECT_EQ(next.response["index"], 1);
  EXPECT_TRUE(next.response["next"].is_null());
  EXPECT_EQ(app_->session().status().state, session::RunState::kRunning);
  const int flight = app_->session().status().flight;
  const auto again = c.call("training_next");
  EXPECT_FALSE(again.ok);
  EXPECT_EQ(again.error,
            "training_next: a training run (practice 1) is flying: training_abort ends it first");
  const auto reset = c.call("reset");
  EXPECT_FALSE(reset.ok);
  EXPECT_EQ(reset.error,
            "reset: a training run (practice 1) is flying: training_abort ends it first");
  EXPECT_FALSE(c.call("select_scenario", R"({"name":"maze"})").ok);
  EXPECT_EQ(app_->session().status().flight, flight);  // the run's flight is still the one flying

  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // it flies a little
  const auto aborted = c.call("training_abort");
  ASSERT_TRUE(aborted.ok) << aborted.error;
  EXPECT_EQ(aborted.response["message"], "aborted: practice 1 recorded as aborted");
  EXPECT_EQ(aborted.response["running"], false);
  EXPECT_EQ(aborted.response["practice_done"], 0);  // an aborted run does not count: it comes again
  EXPECT_EQ(aborted.response["next"], json::parse(R"({"phase":"practice","index":1})"));
  const json& last = aborted.response["last"];
  EXPECT_EQ(last["volunteer"], "api-vol");
  EXPECT_EQ(last["scenario"], "indoor");
  EXPECT_EQ(last["intent"], "rc");
  EXPECT_EQ(last["perception_aware"], false);
  EXPECT_EQ(last["phase"], "practice");
  EXPECT_EQ(last["index"], 1);
  EXPECT_EQ(last["end"], "aborted");
  EXPECT_EQ(last["flight"], flight);
  EXPECT_EQ(last["total"], 6);  // indoor's gates and rings
  EXPECT_EQ(last["passed"], 0);
  EXPECT_TRUE(last["finish_time_s"].is_null());
  EXPECT_GT(last["sim_time_s"].get<double>(), 0.0);
  EXPECT_EQ(last["started_at"].get<std::string>().size(),
            std::string("2024-05-01T12:34:56.789Z").size());
  EXPECT_EQ(app_->session().status().state, session::RunState::kStopped);

  const auto results = c.call("training_results");
  ASSERT_TRUE(results.ok) << results.error;
  ASSERT_EQ(results.response["rows"].size(), 1u);
  EXPECT_EQ(results.response["rows"][0], last);
  ASSERT_EQ(results.response["summary"].size(), 1u);
  EXPECT_EQ(results.response["summary"][0]["volunteer"], "api-vol");
  EXPECT_EQ(results.response["summary"][0]["trials"], 0);  // practice only: no trial yet
  EXPECT_TRUE(results.response["summary"][0]["success_rate_mean"].is_null());
  const std::string csv = results.response["csv"].get<std::string>();
  EXPECT_EQ(csv.rfind("volunteer,scenario,intent,perception_aware,phase,index,end,started_at,", 0),
            0u)
      << csv;
  EXPECT_NE(csv.find("\r\napi-vol,indoor,rc,false,practice,1,aborted," +
                     last["started_at"].get<std::string>() + ",0.0,0,6,"),
            std::string::npos)
      << csv;
  EXPECT_EQ(c.call("training_results", R"({"volunteer":"someone-else"})").response["rows"].size(),
            0u);

  // The CSV over HTTP, as a download.
  const auto http = test::httpGet(app_->port(), "/training/results.csv");
  EXPECT_EQ(http.result_int(), 200);
  EXPECT_EQ(http[boost::beast::http::field::content_type], "text/csv; charset=utf-8");
  EXPECT_EQ(http[boost::beast::http::field::content_disposition],
            "attachment; filename=\"gpa-training-results.csv\"");
  EXPECT_EQ(http.body(), csv);
  EXPECT_EQ(test::httpGet(app_->port(), "/training/results.csv?volunteer=api-vol").body(), csv);
  const auto nobody = test::httpGet(app_->port(), "/training/results.csv?volunteer=nobody");
  EXPECT_EQ(nobody.result_int(), 200);
  EXPECT_EQ(nobody.body(), csv.substr(0, csv.find("\r\n") + 2));  // the header alone
  const auto bad = test::httpGet(app_->port(), "/training/results.csv?volunteer=bad%20id");
  EXPECT_EQ(bad.result_int(), 400);
  EXPECT_EQ(bad.body(), "volunteer: ' ' is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)\n");
  const auto unknown = test::httpGet(app_->port(), "/training/results.csv?who=x");
  EXPECT_EQ(unknown.result_int(), 400);
  EXPECT_EQ(unknown.body(), "unknown query parameter \"who\" (volunteer)\n");
  const auto head =
      test::httpGet(app_->port(), "/training/results.csv", boost::beast::http::verb::head);
  EXPECT_EQ(head.result_int(), 200);
  EXPECT_EQ(head[boost::beast::http::field::content_length], std::to_string(csv.size()));
  EXPECT_TRUE(head.body().empty());

  // The store: one line, the row.
  std::ifstream file(results_ / "training-results.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(file, line));
  EXPECT_EQ(json::parse(line), last);
  EXPECT_FALSE(std::getline(file, line));

  const auto ended = c.call("training_end");
  ASSERT_TRUE(ended.ok) << ended.error;
  EXPECT_EQ(ended.response["active"], false);
  EXPECT_EQ(ended.response["message"], "program of api-vol ended (0 practice, 0 trials recorded)");
  EXPECT_EQ(app_->session().nextFlightOptions().intent,
            sim::OperatorKind::kGaze);  // plain flights again
  // A new subscriber hears the newest status at once.
  FoxgloveClient late(app_->port());
  late.subscribe("/training/status");
  const auto heard_late = nextTrainingStatus(late);
  ASSERT_TRUE(heard_late);
  EXPECT_EQ((*heard_late)["active"], false);
  EXPECT_EQ((*heard_late)["last"]["end"], "aborted");
  EXPECT_EQ(c.call("training_results").response["rows"].size(), 1u);  // results stay
}

TEST_F(TrainingApiTest, ARunThatReachesItsTimeLimitIsRecordedByItself) {
  FoxgloveClient c(app_->port());
  c.subscribe("/session/events");
  const auto begun = c.call(
      "training_begin",
      R"({"volunteer":"t1","scenario":"indoor","intent":"gaze","practice":1,"trials":0,"time_limit_s":0.5})");
  ASSERT_TRUE(begun.ok) << begun.error;
  EXPECT_EQ(begun.response["program"]["perception_aware"], true);  // the default
  ASSERT_TRUE(c.call("training_next").ok);
  std::optional<std::string> recorded;
  bool flight_event = false;
  // The practice flies 0.5 s; the wait gives its flight 5 s, or 10 s of the wall once it stops.
  test::FlightDeadline deadline([this] { return app_->session().status().t; }, 5.0);
  while (!recorded) {
    const auto in = c.untilTopic("/session/events", deadline);
    if (!in) break;
    const json e = json::parse(in->payload);
    if (e["kind"] == "flight")
      flight_event = e["message"] == "time limit 0.5 s reached, 0/6 passed";
    if (e["kind"] == "training" &&
        e["message"].get<std::string>().rfind("practice 1 of 1: ", 0) == 0)
      recorded = e["message"];
  }
  ASSERT_TRUE(recorded) << "no practice recorded in " << deadline.advanced() << " s of flight";
  EXPECT_EQ(*recorded, "practice 1 of 1: time limit 0.5 s reached, 0/6 passed");
  EXPECT_TRUE(flight_event);
  const auto status = c.call("training_status");
  ASSERT_TRUE(status.ok);
  EXPECT_EQ(status.response["running"], false);
  EXPECT_EQ(status.response["complete"], true);
  EXPECT_EQ(status.response["practice_done"], 1);
  EXPECT_EQ(status.response["last"]["end"], "time limit");
  EXPECT_EQ(app_->session().status().state, session::RunState::kFinished);
  const auto next = c.call("training_next");
  EXPECT_FALSE(next.ok);
  EXPECT_EQ(next.error,
            "training_next: the program is complete: training_end, or training_begin a new one");
  const auto start = c.call("start");  // a finished flight does not start again
  EXPECT_FALSE(start.ok);
  EXPECT_NE(start.error.find("reset for a new flight"), std::string::npos) << start.error;
}

TEST_F(TrainingApiTest, PingAnswersTheServersWallClock) {
  FoxgloveClient c(app_->port());
  const auto before = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  const auto r = c.call("ping");
  const auto after = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  ASSERT_TRUE(r.ok) << r.error;
  ASSERT_TRUE(r.response["server_time_ns"].is_number_unsigned()) << r.response.dump();
  const auto t = r.response["server_time_ns"].get<std::int64_t>();
  EXPECT_GE(t, before);  // the same machine's clock, read between our two readings
  EXPECT_LE(t, after);
  EXPECT_FALSE(c.call("ping", "{x").ok);
}

TEST_F(TrainingApiTest, TheSticksChannelTakesThePilotsSticksAndRefusesBadOnes) {
  FoxgloveClient pilot(app_->port(), std::string("/?token=") + kToken);
  const std::uint32_t sticks = pilot.advertise("/operator/sticks", "gpa.SticksInput");
  pilot.publish(sticks,
                R"({"roll":0.2,"pitch":1,"climb":-0.5})");  // accepted: no status comes back
  pilot.sendText(R"({"op":"getParameters","parameterNames":[],"id":"ok"})");
  const auto values = pilot.untilOp("parameterValues");
  ASSERT_TRUE(values);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"roll":1.5,"pitch":0,"climb":0})", "/operator/sticks: roll: 1.5 is outside -1.0..1.0"},
      {R"({"roll":0,"climb":0})", "/operator/sticks: pitch: missing required field"},
      {R"({"roll":0,"pitch":"up","climb":0})",
       "/operator/sticks: pitch: expected a number, got \"up\""},
      {R"({"roll":0,"pitch":0,"climb":-2})", "/operator/sticks: climb: -2.0 is outside -1.0..1.0"},
      {R"([0,0,0])", "/operator/sticks: expected a JSON object"},
  };
  for (const auto& [payload, expected] : cases) {
    pilot.publish(sticks, payload);
    const auto s = pilot.untilOp("status");
    ASSERT_TRUE(s) << payload;
    EXPECT_EQ((*s)["message"], expected);
  }
  FoxgloveClient observer(app_->port());
  const std::uint32_t o = observer.advertise("/operator/sticks");
  observer.untilOp("status");  // the warning
  observer.publish(o, R"({"roll":0,"pitch":1,"climb":0})");
  const auto refused = observer.untilOp("status");
  ASSERT_TRUE(refused);
  EXPECT_NE((*refused)["message"].get<std::string>().find("/operator/sticks: refused"),
            std::string::npos);
}

}  // namespace
}  // namespace gpa::app
