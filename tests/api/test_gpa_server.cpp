// gpa-server's application (server/onboard/app: the live flight behind the API server) in process
// on an ephemeral loopback port, driven by a protocol client written from Foxglove's spec: what a
// client learns on connecting (capabilities, the channels with their schemas, the services), the
// pilot and the observers (an observer's publish refused, the role taken over and released),
// more than 30 kinds of bad message each answered by a status error or a service failure while
// the connection serves on, and the services and parameters doing what they say. The timing
// tests (frame rate, a flown course, many viewers) are in test_gpa_server_live.cpp.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hardware/sim/scenario.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/foxglove_client.hpp"

namespace gpa::app {
namespace {

using nlohmann::json;
using test::FlightDeadline;
using test::FoxgloveClient;
using test::Incoming;

constexpr const char* kToken = "test-pilot-token";

std::filesystem::path makeWebRoot() {
  const auto root =
      std::filesystem::temp_directory_path() / ("gpa_app_web_" + std::to_string(::getpid()));
  std::filesystem::create_directories(root);
  std::ofstream(root / "index.html") << "<!doctype html><title>console</title>";
  return root;
}

GpaAppConfig testConfig() {
  GpaAppConfig c;
  c.api.port = 0;
  c.api.web_root = makeWebRoot();
  c.pilot_token = kToken;
  c.scenario = "racing";
  return c;
}

// The next status message (op "status"), skipping message data and other ops.
std::optional<json> nextStatus(
    FoxgloveClient& c, std::chrono::milliseconds timeout = std::chrono::milliseconds(4000)) {
  return c.untilOp("status", timeout);
}

// The connection still answers: a getParameters with an id comes back as parameterValues.
bool alive(FoxgloveClient& c, const std::string& id) {
  c.sendText(json{{"op", "getParameters"}, {"parameterNames", json::array()}, {"id", id}}.dump());
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (std::chrono::steady_clock::now() < until) {
    auto in = c.next(std::chrono::milliseconds(1000));
    if (in && in->text && in->message.value("op", "") == "parameterValues" &&
        in->message.value("id", "") == id)
      return true;
  }
  return false;
}

class GpaAppTest : public ::testing::Test {
 protected:
  void SetUp() override {
    app_.emplace(testConfig());
    app_->start();
  }
  void TearDown() override { app_->stop(); }
  std::string pilotTarget() const { return std::string("/?token=") + kToken; }
  // A deadline `s` seconds of this session's flight from now.
  FlightDeadline inFlight(double s) {
    return FlightDeadline([this] { return app_->session().status().t; }, s);
  }

  std::optional<GpaApp> app_;
};

TEST_F(GpaAppTest, ConnectingClientLearnsCapabilitiesChannelsAndServices) {
  FoxgloveClient c(app_->port());
  ASSERT_EQ(c.server_info.value("op", ""), "serverInfo");
  const auto caps = c.server_info["capabilities"].get<std::vector<std::string>>();
  for (const char* cap : {"clientPublish", "services", "parameters"}) {
    EXPECT_NE(std::find(caps.begin(), caps.end(), cap), caps.end()) << cap;
  }
  EXPECT_EQ(c.server_info["supportedEncodings"], json::array({"json"}));
  EXPECT_EQ(c.server_info["sessionId"], app_->api().sessionId());
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"/fpv/image", "foxglove.CompressedImage"},
      {"/fpv/annotations", "foxglove.ImageAnnotations"},
      {"/tf", "foxglove.FrameTransform"},
      {"/scene", "foxglove.SceneUpdate"},
      {"/vehicle/state", "gpa.VehicleState"},
      {"/plan/stats", "gpa.PlanStats"},
      {"/session/metrics", "gpa.SessionMetrics"},
      {"/session/events", "gpa.SessionEvent"},
      {"/training/status", "gpa.TrainingStatus"},
      {"/fpv/calibration", "foxglove.CameraCalibration"},
      {"/tf_static", "foxglove.FrameTransform"}};
  EXPECT_EQ(c.channels.size(), expected.size());
  for (const auto& [topic, schema] : expected) {
    ASSERT_EQ(c.channels.count(topic), 1u) << topic;
    EXPECT_EQ(c.channels[topic]["schemaName"], schema) << topic;
    EXPECT_EQ(c.channels[topic]["encoding"], "json") << topic;
    EXPECT_TRUE(json::parse(c.channels[topic]["schema"].get<std::string>()).is_object()) << topic;
  }
  for (const char* s : {"start", "stop", "reset", "select_scenario", "take_pilot", "release_pilot",
                        "save_snapshot", "status", "ping", "training_begin", "training_next",
                        "training_abort", "training_end", "training_status", "training_results"}) {
    EXPECT_EQ(c.services.count(s), 1u) << s;
  }
  // The state streams, stamped with wall-clock nanoseconds of the flight.
  c.subscribe("/vehicle/state");
  const auto state = c.untilTopic("/vehicle/state");
  ASSERT_TRUE(state);
  const json s = json::parse(state->payload);
  EXPECT_EQ(s["scenario"], "racing");
  EXPECT_EQ(s["run_state"], "running");
  EXPECT_EQ(s["mode"], "hover");  // nobody flies it
  const auto now_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::system_clock::now().time_since_epoch())
                          .count();
  EXPECT_NEAR(static_cast<double>(state->timestamp), static_cast<double>(now_ns), 10e9);
  // HTTP on the same port.
  EXPECT_EQ(test::httpGet(app_->port(), "/").result_int(), 200);
  EXPECT_NE(test::httpGet(app_->port(), "/healthz").body().find(app_->api().sessionId()),
            std::string::npos);
}

// /scene: the course as the scenario has it (one line a ring or gate), the obstacles, and the
// global map's voxels once the depth camera has seen something (the drone hovers, the clock runs).
TEST_F(GpaAppTest, SceneCarriesTheCourseAndTheGlobalMapsVoxels) {
  const sim::Scenario racing = sim::loadScenario("racing");
  FoxgloveClient c(app_->port());
  c.subscribe("/scene");
  json scene;
  std::size_t cubes = 0;
  FlightDeadline deadline = inFlight(5.0);  // ten 2 Hz updates
  while (cubes == 0) {
    const auto in = c.untilTopic("/scene", deadline);
    ASSERT_TRUE(in) << "no /scene with the map's voxels in " << deadline.advanced()
                    << " s of the flight";
    scene = json::parse(in->payload);
    for (const json& e : scene["entities"]) {
      if (e["id"] == "map") cubes = e["cubes"].size();
    }
  }
  EXPECT_GT(cubes, 0u);
  std::map<std::string, json> entities;
  for (const json& e : scene["entities"]) entities[e["id"].get<std::string>()] = e;
  ASSERT_EQ(entities.count("course"), 1u);
  EXPECT_EQ(entities["course"]["lines"].size(), racing.course.size());
  EXPECT_EQ(entities["course"]["frame_id"], "world");
  ASSERT_EQ(entities.count("paths"), 1u);
  for (const json& cube : entities["map"]["cubes"]) {  // voxels at the map's resolution or coarser
    EXPECT_GE(cube["size"]["x"].get<double>(), 0.1 - 1e-6);
  }
}

// What a console needs to project the scene into the video: the FPV camera's calibration and its
// place on the body, latched (a new subscriber gets them at once); the scene's course names the
// element to fly through next (racing's ring1, whose centre the scenario file gives as
// [5.0, 0.0, 1.2]); the state carries the true clearance (the drone hovers 1 m over the floor at
// the start, 5 m from the nearest ring: 1 m less its 0.2 m radius).
TEST_F(GpaAppTest, TheFpvCameraIsLatchedAndTheSceneNamesWhatToFlyThroughNext) {
  FoxgloveClient c(app_->port());
  c.subscribe("/fpv/calibration");
  c.subscribe("/tf_static");
  const auto calibration = c.untilTopic("/fpv/calibration");
  ASSERT_TRUE(calibration);
  const json k = json::parse(calibration->payload);
  const geometry::PinholeIntrinsics fpv = eval::defaultFpvCamera().intrinsics;
  EXPECT_EQ(k["width"], fpv.width);
  EXPECT_EQ(k["height"], fpv.height);
  EXPECT_EQ(k["frame_id"], "fpv");
  EXPECT_EQ(k["K"], json::array({fpv.fx, 0.0, fpv.cx, 0.0, fpv.fy, fpv.cy, 0.0, 0.0, 1.0}));
  EXPECT_EQ(k["P"].size(), 12u);
  const auto tf = c.untilTopic("/tf_static");
  ASSERT_TRUE(tf);
  const json t = json::parse(tf->payload);
  EXPECT_EQ(t["parent_frame_id"], "body");
  EXPECT_EQ(t["child_frame_id"], "fpv");
  // The optical axis (camera z) looks along the body's x, the image's right (camera x) is the
  // body's -y.
  const Eigen::Quaterniond q(t["rotation"]["w"].get<double>(), t["rotation"]["x"].get<double>(),
                             t["rotation"]["y"].get<double>(), t["rotation"]["z"].get<double>());
  EXPECT_NEAR((q * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-9);
  EXPECT_NEAR((q * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-9);

  c.subscribe("/scene");
  FlightDeadline deadline = inFlight(2.0);  // a 2 Hz update
  const auto scene = c.untilTopic("/scene", deadline);
  ASSERT_TRUE(scene) << "no /scene in " << deadline.advanced() << " s of the flight";
  std::map<std::string, std::string> meta;
  const json update = json::parse(scene->payload);
  for (const json& e : update["entities"]) {
    if (e["id"] != "course") continue;
    for (const json& kv : e["metadata"])
      meta[kv["key"].get<std::string>()] = kv["value"].get<std::string>();
  }
  EXPECT_EQ(meta["next_id"], "ring1");
  double x = 0, y = 0, z = 0;
  ASSERT_EQ(std::sscanf(meta["next_center"].c_str(), "%lf,%lf,%lf", &x, &y, &z), 3)
      << meta["next_center"];
  EXPECT_NEAR(x, 5.0, 1e-3);
  EXPECT_NEAR(y, 0.0, 1e-3);
  EXPECT_NEAR(z, 1.2, 1e-3);

  c.subscribe("/vehicle/state");
  const auto state = c.untilTopic("/vehicle/state");
  ASSERT_TRUE(state);
  const json v = json::parse(state->payload);
  ASSERT_TRUE(v["clearance"].is_number()) << v.dump();
  EXPECT_NEAR(v["clearance"].get<double>(), v["p"]["z"].get<double>() - 0.2, 1e-6);
  EXPECT_NEAR(v["clearance"].get<double>(), 0.8, 0.05);
}

TEST_F(GpaAppTest, ObserverPublishIsRefusedAndTheFlightIgnoresIt) {
  FoxgloveClient observer(app_->port());
  const std::uint32_t th = observer.advertise("/operator/throttle");
  const auto warned = nextStatus(observer);
  ASSERT_TRUE(warned);
  EXPECT_EQ((*warned)["level"], 1);  // a warning: advertising is allowed, publishing is refused
  EXPECT_NE((*warned)["message"].get<std::string>().find("observer"), std::string::npos) << *warned;
  observer.publish(th, R"({"value":1.0})");
  const auto refused = nextStatus(observer);
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["level"], 2);
  EXPECT_NE((*refused)["message"].get<std::string>().find("/operator/throttle: refused"),
            std::string::npos)
      << *refused;

  FoxgloveClient wrong(app_->port(), "/?token=guess");
  const std::uint32_t wth = wrong.advertise("/operator/throttle");
  nextStatus(wrong);  // the warning
  wrong.publish(wth, R"({"value":1.0})");
  const auto wrong_refused = nextStatus(wrong);
  ASSERT_TRUE(wrong_refused);
  EXPECT_NE((*wrong_refused)["message"].get<std::string>().find("wrong pilot token"),
            std::string::npos);

  // The throttle never reached the flight: the drone still hovers with no desired speed.
  for (int i = 0; i < 20; ++i) observer.publish(th, R"({"value":1.0})");
  observer.subscribe("/vehicle/state");
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const auto state = observer.untilTopic("/vehicle/state");
  ASSERT_TRUE(state);
  const json s = json::parse(state->payload);
  EXPECT_EQ(s["throttle"], 0.0);
  EXPECT_EQ(s["desired_speed"], 0.0);
  EXPECT_TRUE(alive(observer, "after"));
}

TEST_F(GpaAppTest, PilotRoleIsTakenOverAndReleased) {
  FoxgloveClient a(app_->port(), pilotTarget());
  const std::uint32_t ath = a.advertise("/operator/throttle");
  a.publish(ath, R"({"value":0.2})");  // a becomes the pilot: no status comes back
  EXPECT_TRUE(alive(a, "a1"));
  FoxgloveClient b(app_->port(), pilotTarget());
  const std::uint32_t bth = b.advertise("/operator/throttle");
  const auto held = nextStatus(b);
  ASSERT_TRUE(held);
  EXPECT_NE((*held)["message"].get<std::string>().find("held by another connection"),
            std::string::npos)
      << *held;
  EXPECT_FALSE(b.call("take_pilot", R"({"token":"nope"})").ok);
  const auto took = b.call("take_pilot", json{{"token", kToken}}.dump());
  ASSERT_TRUE(took.ok) << took.error;
  EXPECT_EQ(took.response["ok"], true);
  b.publish(bth, R"({"value":0.3})");
  EXPECT_TRUE(alive(b, "b1"));  // accepted: nothing but the parameter values came back
  a.publish(ath, R"({"value":0.9})");
  const auto a_refused = nextStatus(a);
  ASSERT_TRUE(a_refused);
  EXPECT_NE((*a_refused)["message"].get<std::string>().find("refused"), std::string::npos);
  const auto status = b.call("status");
  ASSERT_TRUE(status.ok);
  EXPECT_EQ(status.response["pilot"], status.response["you"]);
  const auto released = b.call("release_pilot");
  ASSERT_TRUE(released.ok) << released.error;
  EXPECT_FALSE(b.call("release_pilot").ok);  // not the pilot any more
  EXPECT_TRUE(b.call("status").response["pilot"].is_null());
}

// One bad message: how to send it, and what the answer must say.
struct BadCase {
  std::string name;
  std::function<void(FoxgloveClient&, std::uint32_t gaze, std::uint32_t throttle)> send;
  std::string expected;  // in the status (or service failure) message
  bool service = false;  // answered by serviceCallFailure, not status
};

std::string binary(std::initializer_list<int> bytes) {
  std::string s;
  for (int b : bytes) s.push_back(static_cast<char>(b));
  return s;
}

TEST_F(GpaAppTest, ThirtyKindsOfBadMessageEachGetANamedErrorAndTheConnectionServesOn) {
  auto text = [](std::string t) {
    return [t](FoxgloveClient& c, std::uint32_t, std::uint32_t) { c.sendText(t); };
  };
  auto gaze = [](std::string p) {
    return [p](FoxgloveClient& c, std::uint32_t g, std::uint32_t) { c.publish(g, p); };
  };
  auto throttle = [](std::string p) {
    return [p](FoxgloveClient& c, std::uint32_t, std::uint32_t t) { c.publish(t, p); };
  };
  auto bin = [](std::string b) {
    return [b](FoxgloveClient& c, std::uint32_t, std::uint32_t) { c.sendBinary(b); };
  };
  auto call = [](std::string service, std::string request, std::string encoding = "json") {
    return [=](FoxgloveClient& c, std::uint32_t, std::uint32_t) {
      c.sendCall(service, request, encoding);
    };
  };
  const std::vector<BadCase> cases = {
      {"not JSON", text("{\"op\":"), "not JSON: syntax error"},
      {"not an object", text("[1,2,3]"), "must be a JSON object"},
      {"no op", text(R"({"subscriptions":[]})"), "missing \"op\""},
      {"op not a string", text(R"({"op":7})"), "op: expected a string, got 7"},
      {"unknown op", text(R"({"op":"fly"})"), "unknown op \"fly\""},
      {"number beyond double",
       text(R"({"op":"subscribe","subscriptions":[{"id":1e400,"channelId":1}]})"),
       "beyond the range"},
      {"subscribe: id a string",
       text(R"({"op":"subscribe","subscriptions":[{"id":"a","channelId":1}]})"),
       "subscriptions[0].id"},
      {"subscribe: negative id",
       text(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})"),
       "must not be negative"},
      {"subscribe: unknown channel",
       text(R"({"op":"subscribe","subscriptions":[{"id":5,"channelId":4242}]})"),
       "no channel 4242"},
      {"unsubscribe: unknown", text(R"({"op":"unsubscribe","subscriptionIds":[77]})"),
       "no subscription 77"},
      {"advertise: not json",
       text(
           R"({"op":"advertise","channels":[{"id":50,"topic":"/operator/gaze","encoding":"protobuf","schemaName":"x"}]})"),
       "only json"},
      {"advertise: unknown topic",
       text(
           R"({"op":"advertise","channels":[{"id":51,"topic":"/motors","encoding":"json","schemaName":"x"}]})"),
       "/motors: not a client channel"},
      {"advertise: id in use",
       text(
           R"({"op":"advertise","channels":[{"id":1,"topic":"/operator/gaze","encoding":"json","schemaName":"x"}]})"),
       "already advertised"},
      {"unadvertise: unknown", text(R"({"op":"unadvertise","channelIds":[99]})"),
       "client channel 99 is not advertised"},
      {"data on an unadvertised channel", bin(binary({1, 9, 0, 0, 0, '{', '}'})),
       "channel 9 is not advertised"},
      {"gaze: not JSON", gaze("{u:0.5}"), "/operator/gaze: not JSON"},
      {"gaze: NaN", gaze(R"({"u":NaN,"v":0.5})"), "/operator/gaze: not JSON"},
      {"gaze: not an object", gaze("[0.5,0.5]"), "/operator/gaze: expected a JSON object"},
      {"gaze: u a string", gaze(R"({"u":"left","v":0.5})"), "u: expected a number, got \"left\""},
      {"gaze: v missing", gaze(R"({"u":0.5})"), "v: missing required field"},
      {"gaze: u out of range", gaze(R"({"u":1.5,"v":0.5})"), "u: 1.5 is outside 0.0..1.0"},
      {"gaze: confidence out of range", gaze(R"({"u":0.5,"v":0.5,"confidence":2})"),
       "confidence: 2"},
      {"gaze: source not a string", gaze(R"({"u":0.5,"v":0.5,"source":5})"),
       "source: expected a string, got 5"},
      {"throttle: above 1", throttle(R"({"value":1.5})"), "value: 1.5 is outside"},
      {"throttle: negative", throttle(R"({"value":-0.1})"), "value: -0.1 is outside"},
      {"throttle: a string", throttle(R"({"value":"full"})"),
       "value: expected a number, got \"full\""},
      {"throttle: infinite", throttle(R"({"value":Infinity})"), "/operator/throttle: not JSON"},
      {"throttle: huge exponent", throttle(R"({"value":1e999})"), "/operator/throttle: not JSON"},
      {"binary: empty", bin(""), "binary frame: empty"},
      {"binary: unknown opcode", bin(binary({0x7f, 1, 2, 3})), "unknown opcode 0x7f"},
      {"binary: truncated message data", bin(binary({1, 2})), "needs at least 5"},
      {"binary: truncated service call", bin(binary({2, 1, 0, 0, 0})), "needs at least 13"},
      {"oversized text frame",
       text(std::string(R"({"op":"subscribe","x":")") + std::string(70000, 'a') + "\"}"),
       "over the limit"},
      {"getParameters: unknown name",
       text(R"({"op":"getParameters","parameterNames":["warp.factor"]})"),
       "no parameter \"warp.factor\""},
      {"setParameters: unknown name",
       text(R"({"op":"setParameters","parameters":[{"name":"warp","value":9}]})"),
       "no such parameter"},
      {"setParameters: out of range",
       text(R"({"op":"setParameters","parameters":[{"name":"planner.drone_radius","value":7}]})"),
       "7.0 is outside"},
      {"setParameters: a string",
       text(R"({"op":"setParameters","parameters":[{"name":"planner.weights.time","value":"x"}]})"),
       "expected a number"},
      {"service: unknown id",
       [](FoxgloveClient& c, std::uint32_t, std::uint32_t) { c.sendCallId(4242, "{}"); },
       "no service 4242", true},
      {"service: bad encoding", call("status", "{}", "cbor"), "\"cbor\" is not supported", true},
      {"service: request not JSON", call("select_scenario", "{name"), "request: not JSON", true},
      {"service: unknown scenario", call("select_scenario", R"({"name":"moon"})"),
       "no scenario \"moon\"", true},
      {"service: scenario name missing", call("select_scenario", "{}"),
       "name: expected a scenario name", true},
      {"service: wrong pilot token", call("take_pilot", R"({"token":"x"})"), "wrong pilot token",
       true},
      {"service: token not a string", call("take_pilot", R"({"token":5})"),
       "token: expected the pilot token", true},
      {"service: snapshot while nobody flies", call("save_snapshot", "{}"), "no replan within",
       true},
  };
  ASSERT_GE(cases.size(), 30u);  // at least 30 kinds of bad input (server/README.md counts them)

  FoxgloveClient pilot(app_->port(), pilotTarget());
  const std::uint32_t g = pilot.advertise("/operator/gaze");
  const std::uint32_t t = pilot.advertise("/operator/throttle");
  ASSERT_EQ(g, 1u);  // (the "id in use" case relies on it)
  ASSERT_TRUE(alive(pilot, "start"));
  pilot.subscribe("/vehicle/state");  // the stream goes on around the errors
  int k = 0;
  for (const BadCase& bad : cases) {
    SCOPED_TRACE(bad.name);
    bad.send(pilot, g, t);
    std::optional<std::string> answer;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!answer && std::chrono::steady_clock::now() < until) {
      auto in = pilot.next(std::chrono::milliseconds(1000));
      if (!in || !in->text) continue;
      const std::string op = in->message.value("op", "");
      if ((bad.service && op == "serviceCallFailure") || (!bad.service && op == "status"))
        answer = in->message.value("message", "");
    }
    ASSERT_TRUE(answer) << "no answer";
    EXPECT_NE(answer->find(bad.expected), std::string::npos) << "answer: " << *answer;
    ASSERT_TRUE(alive(pilot, "after " + std::to_string(k++)));
  }
  // And the flight went on: the state still streams, and the server still runs.
  EXPECT_TRUE(pilot.untilTopic("/vehicle/state"));
  EXPECT_GE(app_->api().stats().errors_sent, cases.size());
}

// The one bad message that ends a connection: a text frame that is not UTF-8 (RFC 6455 makes the
// server fail it with close code 1007; Beast does). The server and the other clients go on.
TEST_F(GpaAppTest, TextThatIsNotUtf8ClosesOnlyThatConnection) {
  FoxgloveClient watcher(app_->port());
  watcher.subscribe("/vehicle/state");
  FoxgloveClient bad(app_->port());
  bad.sendText(
      std::string("{\"op\":\"subscribe\",\"x\":\"\xc3\x28\"}"));  // 0xC3 0x28: an invalid sequence
  std::optional<Incoming> after;
  for (int i = 0; i < 5 && (after = bad.next(std::chrono::milliseconds(1000))); ++i) {
  }
  EXPECT_FALSE(after) << "the connection should be closed";
  EXPECT_TRUE(watcher.untilTopic("/vehicle/state"));
  FoxgloveClient next(app_->port());
  EXPECT_EQ(next.server_info.value("op", ""), "serverInfo");
}

TEST_F(GpaAppTest, RateLimitDropsAFloodAndSaysSo) {
  FoxgloveClient c(app_->port());
  for (int i = 0; i < 1200; ++i) c.sendText(R"({"op":"unsubscribe","subscriptionIds":[]})");
  bool told = false;
  for (int i = 0; i < 50 && !told; ++i) {
    const auto s = nextStatus(c, std::chrono::milliseconds(1000));
    if (!s) break;
    told = (*s)["message"].get<std::string>().find("rate limit") != std::string::npos;
  }
  EXPECT_TRUE(told);
  EXPECT_GT(app_->api().stats().rate_limited, 0u);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the bucket refills
  EXPECT_TRUE(alive(c, "after the flood"));
}

TEST_F(GpaAppTest, ServicesControlTheFlightAndParametersAreListedAndSet) {
  FoxgloveClient c(app_->port());
  c.subscribe("/vehicle/state");
  auto state = [&] {
    const auto in = c.untilTopic("/vehicle/state");
    return in ? json::parse(in->payload) : json::object();
  };
  ASSERT_TRUE(c.call("stop").ok);
  EXPECT_EQ(app_->session().status().state, session::RunState::kStopped);
  const double t_stopped = app_->session().status().t;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(app_->session().status().t, t_stopped);  // the clock stands still
  ASSERT_TRUE(c.call("start").ok);
  EXPECT_EQ(app_->session().status().state, session::RunState::kRunning);
  const auto reset = c.call("reset");
  ASSERT_TRUE(reset.ok) << reset.error;
  EXPECT_EQ(app_->session().status().flight, 1);
  const auto selected = c.call("select_scenario", R"({"name":"indoor"})");
  ASSERT_TRUE(selected.ok) << selected.error;
  json s = json::object();
  for (int i = 0; i < 50 && s.value("scenario", "") != "indoor"; ++i) s = state();
  EXPECT_EQ(s["scenario"], "indoor");
  EXPECT_EQ(s["flight"], 2);
  const auto status = c.call("status");
  ASSERT_TRUE(status.ok);
  EXPECT_EQ(status.response["scenario"], "indoor");
  EXPECT_EQ(status.response["state"], "running");

  c.sendText(R"({"op":"getParameters","parameterNames":[],"id":"all"})");
  const auto values = c.untilOp("parameterValues");
  ASSERT_TRUE(values);
  EXPECT_GE((*values)["parameters"].size(), 10u);
  c.sendText(
      R"({"op":"setParameters","parameters":[{"name":"planner.weights.visibility","value":0}],"id":"set"})");
  const auto set = c.untilOp("parameterValues");
  ASSERT_TRUE(set);
  ASSERT_EQ((*set)["parameters"].size(), 1u);
  EXPECT_EQ((*set)["parameters"][0]["name"], "planner.weights.visibility");
  EXPECT_EQ((*set)["parameters"][0]["value"], 0.0);
  EXPECT_EQ(app_->session().runtimeConfig().planner.optimizer.weights.visibility, 0.0);
}

// An eye tracker as the gaze source (--gaze pupil:...) that never answers: a loopback port whose
// connections the kernel accepts but nobody serves, so Pupil Remote's requests time out. The gaze
// is lost and told (once), the status service says so, the mouse gaze is refused, the drone hovers;
// a --gaze that cannot be read stops the app before it starts, naming the fault.
TEST(GpaAppEyeTracker, ADeviceThatNeverAnswersIsToldAsGazeLostAndTheMouseGazeIsRefused) {
  const int silent = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(silent, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(silent, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(silent, 8), 0);
  socklen_t length = sizeof address;
  ASSERT_EQ(::getsockname(silent, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const std::string spec =
      "pupil:tcp://127.0.0.1:" + std::to_string(ntohs(address.sin_port)) + "?surface=fpv";

  GpaAppConfig c = testConfig();
  c.gaze = spec;
  GpaApp app(c);
  app.start();
  FoxgloveClient pilot(app.port(), std::string("/?token=") + kToken);
  pilot.subscribe("/session/events");
  std::optional<json> lost;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(8);
  while (!lost && std::chrono::steady_clock::now() < until) {
    const auto in = pilot.untilTopic("/session/events", std::chrono::milliseconds(1000));
    if (!in) continue;
    const json e = json::parse(in->payload);
    if (e["kind"] == "gaze") lost = e;
  }
  ASSERT_TRUE(lost) << "no \"gaze\" event within 8 s";
  EXPECT_NE(lost->at("message").get<std::string>().find("does not answer: gaze lost"),
            std::string::npos)
      << *lost;
  const auto status = pilot.call("status");
  ASSERT_TRUE(status.ok) << status.error;
  EXPECT_EQ(status.response["gaze_source"], "pupil");
  const json& gaze = status.response["gaze"];
  EXPECT_EQ(gaze["endpoint"], spec);
  EXPECT_EQ(gaze["connected"], false);
  EXPECT_EQ(gaze["connections"], 0);
  EXPECT_TRUE(gaze["clock_offset_s"].is_null());
  EXPECT_NE(gaze["last_error"].get<std::string>().find("does not answer"), std::string::npos);

  const std::uint32_t g = pilot.advertise("/operator/gaze");
  pilot.publish(g, R"({"u":0.5,"v":0.5,"confidence":1})");
  const auto refused = nextStatus(pilot);
  ASSERT_TRUE(refused);
  EXPECT_EQ((*refused)["level"], 2);
  EXPECT_NE((*refused)["message"].get<std::string>().find(
                "/operator/gaze: refused: the gaze comes from the pupil eye tracker"),
            std::string::npos)
      << *refused;
  EXPECT_EQ(app.session().status().mode, runtime::Mode::kHover);
  app.stop();
  ::close(silent);

  for (const auto& [bad, expected] : std::vector<std::pair<std::string, std::string>>{
           {"eyes", "--gaze eyes: expected browser or pupil:tcp://HOST[:PORT][?surface=NAME]"},
           {"pupil:tcp://127.0.0.1:0", "port: expected 1..65535, got \"0\""},
           {"pupil:tcp://127.0.0.1?surface=a b", "surface: expected a name"}}) {
    GpaAppConfig b = testConfig();
    b.gaze = bad;
    try {
      GpaApp refused_app(b);
      ADD_FAILURE() << bad << ": accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace gpa::app
