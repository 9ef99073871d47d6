// gpa-server --replay (server/onboard/app/replay_app, server/onboard/replay/player) in process on
// an ephemeral loopback port, on a recording written here with known content (4 s of a 50 Hz
// state channel, latched calibration, events): every message comes back, in order, with its
// recorded time and bytes; pause stops the stream; seek hands over the flight as it stood there
// and plays on from there; the speed is kept within 0.25 .. 4; a client channel is refused (a
// replay never flies); a recording cut short plays to its last chunk and says so. Real time, at
// 4x: label `live`.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "server/files/mcap/mcap_writer.hpp"
#include "server/onboard/app/replay_app.hpp"
#include "tests/common/foxglove_client.hpp"
#include "tests/common/gpa_plan_runner.hpp"

namespace gpa::app {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using test::FoxgloveClient;

constexpr std::uint64_t kStart = 1'800'000'000'000'000'000ull;
constexpr int kStates = 200;  // 4 s at 50 Hz

std::uint64_t stateTime(int i) { return kStart + static_cast<std::uint64_t>(i) * 20'000'000ull; }

// A recording as gpa-server writes one: /vehicle/state (50 Hz), /fpv/calibration (latched, once),
// /session/events (one of a kind, every second).
void writeRecording(const std::filesystem::path& path, bool cut_short = false) {
  mcap::WriterOptions o;
  o.chunk_size = 4096;
  mcap::McapWriter w(path, o);
  const std::uint16_t s = w.addSchema("gpa.VehicleState", "jsonschema", R"({"type":"object"})");
  const std::uint16_t state = w.addChannel(s, "/vehicle/state", "json");
  const std::uint16_t calibration =
      w.addChannel(s, "/fpv/calibration", "json", {{"latched", "true"}});
  const std::uint16_t events =
      w.addChannel(s, "/session/events", "json", {{"every_message", "true"}});
  w.addMetadata({"session", {{"scenario", "racing"}}});
  w.write(calibration, 0, kStart, kStart, R"({"width":640})");
  for (int i = 0; i < kStates; ++i) {
    w.write(state, static_cast<std::uint32_t>(i), stateTime(i), stateTime(i),
            json{{"i", i}, {"t", i * 0.02}}.dump());
    if (i % 50 == 0)
      w.write(events, static_cast<std::uint32_t>(i / 50), stateTime(i), stateTime(i),
              json{{"kind", "session"}, {"message", "second " + std::to_string(i / 50)}}.dump());
  }
  w.close();
  if (cut_short) std::filesystem::resize_file(path, std::filesystem::file_size(path) * 2 / 3);
}

struct Replay {
  test::TempDir dir;
  std::unique_ptr<ReplayApp> app;
  explicit Replay(bool cut_short = false, bool autoplay = false) {
    writeRecording(dir.path / "flight.mcap", cut_short);
    std::filesystem::create_directories(dir.path / "web");
    std::ofstream(dir.path / "web" / "index.html") << "<!doctype html><title>console</title>";
    ReplayAppConfig c;
    c.api.port = 0;
    c.api.web_root = dir.path / "web";
    c.file = dir.path / "flight.mcap";
    c.autoplay = autoplay;
    app = std::make_unique<ReplayApp>(c);
    app->start();
  }
};

// The /vehicle/state messages' "i" a client reads within `for_time`.
std::vector<int> statesRead(FoxgloveClient& c, std::chrono::milliseconds for_time,
                            std::vector<std::uint64_t>* times = nullptr) {
  std::vector<int> out;
  const auto end = std::chrono::steady_clock::now() + for_time;
  while (std::chrono::steady_clock::now() < end) {
    const auto in = c.next(50ms);
    if (!in || in->text || in->topic != "/vehicle/state") continue;
    out.push_back(json::parse(in->payload)["i"].get<int>());
    if (times) times->push_back(in->timestamp);
  }
  return out;
}

TEST(ReplayTest, PlaysEveryMessageInOrderWithItsRecordedTimeAndPausesAndSeeks) {
  Replay r;
  FoxgloveClient c(r.app->port(), "/");
  c.subscribe("/vehicle/state");
  c.subscribe("/fpv/calibration");
  // Paused at the start: nothing flows.
  EXPECT_TRUE(statesRead(c, 300ms).empty());
  auto speed = c.call("replay_speed", R"({"speed":4})");
  ASSERT_TRUE(speed.ok) << speed.error;
  EXPECT_EQ(speed.response["speed"], 4.0);
  c.sendCall("replay_play", "{}");  // not call(): it would drop the states sent before its answer
  std::vector<std::uint64_t> times;
  const std::vector<int> seen = statesRead(c, 2500ms, &times);  // 4 s at 4x: about 1 s
  ASSERT_EQ(seen.size(), static_cast<std::size_t>(kStates));
  for (int i = 0; i < kStates; ++i) {
    EXPECT_EQ(seen[i], i);
    EXPECT_EQ(times[i], stateTime(i));
  }
  auto status = c.call("replay_status");
  ASSERT_TRUE(status.ok);
  EXPECT_EQ(status.response["ended"], true);
  EXPECT_EQ(status.response["playing"], false);
  EXPECT_NEAR(status.response["duration_s"].get<double>(), (kStates - 1) * 0.02, 1e-9);
  EXPECT_EQ(status.response["metadata"]["session"]["scenario"], "racing");

  // Seek to 2 s: the state as it stood there at once (i = 100), then on from there once played.
  // (Sent without waiting for the answer: call() would drop what comes before it.)
  c.sendCall("replay_seek", R"({"position_s":2.0})");
  const std::vector<int> at = statesRead(c, 300ms);
  ASSERT_EQ(at.size(), 1u);
  EXPECT_EQ(at[0], 100);
  c.sendCall("replay_play", "{}");
  std::vector<int> after = statesRead(c, 150ms);
  c.sendCall("replay_pause", "{}");
  for (int i : statesRead(c, 300ms)) after.push_back(i);  // what was in flight, then nothing
  EXPECT_TRUE(statesRead(c, 300ms).empty()) << "paused, yet the stream goes on";
  ASSERT_FALSE(after.empty());
  EXPECT_EQ(after.front(), 101);
  for (std::size_t k = 1; k < after.size(); ++k) EXPECT_EQ(after[k], after[k - 1] + 1);
}

TEST(ReplayTest, BadControlsAndClientChannelsAreRefusedNamingWhy) {
  Replay r;
  FoxgloveClient c(r.app->port(), "/");
  const auto slow = c.call("replay_speed", R"({"speed":0.1})");
  EXPECT_FALSE(slow.ok);
  EXPECT_NE(slow.error.find("0.25 .. 4"), std::string::npos) << slow.error;
  const auto far = c.call("replay_seek", R"({"position_s":99})");
  EXPECT_FALSE(far.ok);
  EXPECT_NE(far.error.find("outside"), std::string::npos) << far.error;
  const auto bad = c.call("replay_seek", R"({"position_s":"x"})");
  EXPECT_FALSE(bad.ok);
  // A replay never flies: gaze is refused.
  c.advertise("/operator/gaze", "gpa.GazeInput");
  bool refused = false;
  for (int i = 0; i < 40 && !refused; ++i) {
    const auto in = c.next(100ms);
    refused = in && in->text && in->message.value("op", "") == "status" &&
              in->message.value("message", "").find("nobody flies") != std::string::npos;
  }
  EXPECT_TRUE(refused);
  EXPECT_TRUE(c.call("replay_status").ok);  // and it serves on
}

TEST(ReplayTest, ARecordingCutShortPlaysToItsLastChunkAndSaysWhereItEnds) {
  Replay r(/*cut_short=*/true, /*autoplay=*/false);
  FoxgloveClient c(r.app->port(), "/");
  c.subscribe("/vehicle/state");
  const auto status = c.call("replay_status");
  ASSERT_TRUE(status.ok);
  EXPECT_NE(status.response["note"].get<std::string>().find("ends early: byte"), std::string::npos)
      << status.response.dump();
  const int messages = status.response["messages"].get<int>();
  EXPECT_GT(messages, 20);
  EXPECT_LT(messages, kStates + 6);
  ASSERT_TRUE(c.call("replay_speed", R"({"speed":4})").ok);
  c.sendCall("replay_play", "{}");  // not call(): it would drop the states sent before its answer
  const std::vector<int> seen = statesRead(c, 2000ms);
  ASSERT_FALSE(seen.empty());
  for (std::size_t k = 0; k < seen.size(); ++k) EXPECT_EQ(seen[k], static_cast<int>(k));
}

TEST(ReplayTest, ANonRecordingIsRefusedNamingTheFile) {
  test::TempDir dir;
  std::ofstream(dir.path / "x.mcap") << "not a recording";
  ReplayAppConfig c;
  c.api.port = 0;
  c.api.web_root = dir.path;
  c.file = dir.path / "x.mcap";
  try {
    ReplayApp app(c);
    FAIL() << "played a file that is not MCAP";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("x.mcap"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gpa::app
