// gpa-server's flight recordings read by Foxglove's own MCAP reader (label `oracle`):
//   - a racing flight flown through the API by the network pilot (up to 60 s, or to the finish)
//     leaves one .mcap that @mcap/core reads, indexed and streamed, with the per-channel counts the
//     server reports (the `recordings` service), every JSON message valid against its channel's
//     schema, and everything the planner consumed in it (tests/oracle/mcap/recording.mjs);
//     and that gpa-server --replay serves to Foxglove's own client (@foxglove/ws-protocol), every
//     message the file's, byte for byte (tests/oracle/mcap/replay.mjs); and that gpa-plan replay
//     re-plans replan by replan to the bit (every replan's statistics, every setpoint);
//   - a gpa-server killed by SIGKILL mid-flight leaves a file that @mcap/core's streaming reader
//     reads up to its last complete chunk, and that our reader reads as far, naming the byte where
//     it ends (mcap_peer read).
// Real time: the flights are paced to the wall clock.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <string>
#include <thread>

#include "hardware/sim/scenario.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/child_process.hpp"
#include "tests/common/foxglove_client.hpp"
#include "tests/common/gpa_plan_runner.hpp"
#include "tests/common/network_pilot.hpp"

namespace gpa::app {
namespace {

using namespace std::chrono_literals;
using nlohmann::json;
using test::FoxgloveClient;
using test::NetworkPilot;

constexpr const char* kToken = "recording-token";

// node ARGS (a script and its arguments): its exit status (0: every check passed); what it
// printed goes to the test's output.
int runNode(const std::string& args) {
  const std::string command = std::string(GPA_NODE) + " " + args;
  std::printf("running %s\n", command.c_str());
  std::fflush(stdout);
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

// The recordings service's entry for a file, once it is complete (closed); null after timeout.
json completedRecording(FoxgloveClient& client, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    const auto r = client.call("recordings");
    EXPECT_TRUE(r.ok) << r.error;
    if (r.ok)
      for (const json& rec : r.response["recordings"])
        if (rec["complete"].get<bool>()) return rec;
    std::this_thread::sleep_for(200ms);
  }
  return nullptr;
}

TEST(RecordingOracle, ARacingFlightReadsInMcapCoreWithTheServersCounts) {
  test::TempDir dir;
  GpaAppConfig c;
  c.api.port = 0;
  c.api.web_root = dir.path / "web";
  std::filesystem::create_directories(c.api.web_root);
  std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
  c.pilot_token = kToken;
  c.scenario = "racing";
  c.results_dir = dir.path / "results";
  c.record = true;
  c.record_dir = dir.path / "recordings";
  GpaApp app(c);
  app.start();
  const sim::Scenario scenario = sim::loadScenario("racing");
  {
    NetworkPilot pilot(app.port(), scenario, kToken);
    const auto end = std::chrono::steady_clock::now() + 75s;
    while (std::chrono::steady_clock::now() < end && pilot.flownTime() < 60.0 &&
           app.session().status().state != session::RunState::kFinished)
      std::this_thread::sleep_for(100ms);
    std::printf("flown %.1f s: %d rings passed, %d missed, %d collisions\n", pilot.flownTime(),
                pilot.passed(), pilot.missed(), pilot.collisions());
    EXPECT_GT(pilot.flownTime(), 20.0);
    EXPECT_GT(pilot.passed(), 3);
  }
  app.session().reset();  // the flight is over: its recording closes
  FoxgloveClient observer(app.port(), "/");
  const json rec = completedRecording(observer, 30s);
  ASSERT_FALSE(rec.is_null()) << "no complete recording listed";
  EXPECT_EQ(rec["error"], "");
  EXPECT_EQ(rec["flight"], 0);
  const std::filesystem::path file = c.record_dir / rec["file"].get<std::string>();
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  EXPECT_EQ(std::filesystem::file_size(file), rec["bytes"].get<std::uint64_t>());
  const std::filesystem::path counts = dir.path / "counts.json";
  std::ofstream(counts) << rec.dump();
  EXPECT_EQ(runNode(std::string(GPA_RECORDING_ORACLE) + " " + file.string() + " --counts " +
                    counts.string()),
            0);
  // The same file served by gpa-server --replay, watched through Foxglove's own client.
  {
    test::ChildProcess replay(
        GPA_SERVER_EXE,
        {"--port", "0", "--bind", "127.0.0.1", "--web-root", c.api.web_root.string(), "--replay",
         file.string(), "--replay-paused"},
        dir.path / "replay.log");
    ASSERT_GT(replay.pid(), 0);
    const auto listening =
        replay.waitFor(std::regex(R"(listening on http://127\.0\.0\.1:(\d+))"), 30s);
    ASSERT_TRUE(listening) << replay.output();
    EXPECT_EQ(
        runNode(std::string(GPA_REPLAY_ORACLE) + " " + (*listening)[1].str() + " " + file.string()),
        0);
  }
  // Re-planned offline from the recorded inputs: the same plans, to the bit.
  {
    const test::PlanRun run = test::runCommand(GPA_PLAN_EXE, "replay " + file.string());
    ASSERT_EQ(run.exit_code, 0) << run.err;
    std::printf("%s", run.err.c_str());
    const json report = json::parse(run.out);
    EXPECT_EQ(report["note"], "");
    EXPECT_EQ(report["config_changes"].size(), 0u);
    EXPECT_GT(report["replans"]["recorded"].get<int>(), 100);
    EXPECT_EQ(report["replans"]["rerun"], report["replans"]["recorded"]);
    EXPECT_EQ(report["replans"]["identical"], report["replans"]["recorded"])
        << report["replans"]["first_difference"].dump();
    EXPECT_EQ(report["setpoints"]["different"], 0)
        << "first at t = " << report["setpoints"]["first_difference_t"];
    EXPECT_EQ(report["reproduced"], true);
  }
  // Only one file: this flight's.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(c.record_dir))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  app.stop();
}

TEST(RecordingOracle, AServerKilledMidFlightLeavesAFileReadableToItsLastChunk) {
  test::TempDir dir;
  std::filesystem::create_directories(dir.path / "web");
  std::ofstream(dir.path / "web" / "index.html") << "<!doctype html><title>console</title>";
  test::ChildProcess server(
      GPA_SERVER_EXE,
      {"--port", "0", "--bind", "127.0.0.1", "--pilot-token", kToken, "--web-root",
       (dir.path / "web").string(), "--results-dir", (dir.path / "results").string(),
       "--record-dir", (dir.path / "recordings").string(), "--scenario", "racing"},
      dir.path / "server.log");
  ASSERT_GT(server.pid(), 0);
  const auto listening =
      server.waitFor(std::regex(R"(listening on http://127\.0\.0\.1:(\d+))"), 30s);
  ASSERT_TRUE(listening) << server.output();
  const unsigned short port = static_cast<unsigned short>(std::stoi((*listening)[1].str()));
  const sim::Scenario scenario = sim::loadScenario("racing");
  {
    NetworkPilot pilot(port, scenario, kToken);
    const auto end = std::chrono::steady_clock::now() + 30s;
    while (std::chrono::steady_clock::now() < end && pilot.flownTime() < 8.0)
      std::this_thread::sleep_for(100ms);
    EXPECT_GE(pilot.flownTime(), 8.0);
    const int status = server.kill(SIGKILL);  // mid-flight, the pilot still connected
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  std::filesystem::path file;
  for (const auto& e : std::filesystem::directory_iterator(dir.path / "recordings"))
    if (e.path().extension() == ".mcap") file = e.path();
  ASSERT_FALSE(file.empty()) << "no recording";
  EXPECT_EQ(runNode(std::string(GPA_RECORDING_ORACLE) + " " + file.string() +
                    " --truncated --peer " + GPA_MCAP_PEER),
            0);
}

}  // namespace
}  // namespace gpa::app
