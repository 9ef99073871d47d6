// gpa-eval as a user runs it: a small scenario file (two rings straight ahead, then a goal),
// trials with each operator, the table and the JSON (its metric keys), the same numbers for the
// same seed, two shards merged into the very summary of one run, replan snapshots that gpa-plan
// replans alike, and a clear error for each bad argument.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common/gpa_plan_runner.hpp"
#include "server/files/mcap/mcap_reader.hpp"

namespace gpa::test {
namespace {

const char* kTwoRings = R"({
  "name": "two_rings",
  "bounds": {"min": [-2, -5, 0], "max": [14, 5, 3]},
  "start": {"position": [0, 0, 1], "yaw_deg": 0},
  "task": {"desired_speed": 1.2, "time_limit_s": 30, "goal": {"position": [11, 0, 1], "radius": 0.8}},
  "obstacles": [
    {"id": "r1", "kind": "ring", "center": [4, 0, 1.1], "inner_radius": 0.5, "thickness": 0.1},
    {"id": "r2", "kind": "ring", "center": [8, 0.5, 1.2], "inner_radius": 0.5, "thickness": 0.1, "yaw_deg": 10},
    {"id": "pillar", "kind": "cylinder", "center": [6, -1.5], "radius": 0.2, "z": [0, 2.5]}
  ],
  "course": ["r1", "r2"]
})";

struct EvalRun {
  PlanRun run;
  nlohmann::json doc;
};

EvalRun evalRun(const TempDir& dir, const std::string& args) {
  EvalRun r;
  const std::string json = dir.path.string() + "/out.json";
  std::filesystem::remove(json);
  r.run = runCommand(GPA_EVAL_EXE, args + " --json " + json + " --quiet");
  if (std::filesystem::exists(json)) r.doc = nlohmann::json::parse(readTextFile(json));
  return r;
}

TEST(GpaEval, FliesTheCourseAndReportsTheIssuesKeys) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string traces = dir.path.string() + "/traces/nested";  // made by gpa-eval
  const EvalRun r = evalRun(
      dir, "--scenario " + scenario + " --operator gaze --trials 2 --seed 5 --trace-dir " + traces);
  ASSERT_EQ(r.run.exit_code, 0) << r.run.err;
  for (const char* file : {"/trial-5.csv", "/trial-6.csv", "/replans-5.csv", "/replans-6.csv"}) {
    ASSERT_TRUE(std::filesystem::exists(traces + file)) << file;
  }
  EXPECT_EQ(readTextFile(traces + "/trial-5.csv")
                .rfind("t,x,y,z,vx,vy,vz,speed,desired_speed,flying,yaw,clearance\n", 0),
            0u);
  EXPECT_EQ(readTextFile(traces + "/replans-6.csv").rfind("t,status,reason,", 0), 0u);
  EXPECT_NE(r.run.out.find("two_rings, gaze operator, 2 trials"), std::string::npos) << r.run.out;
  EXPECT_NE(r.run.out.find("x real time"), std::string::npos);
  EXPECT_EQ(r.doc["scenario"], "two_rings");
  EXPECT_EQ(r.doc["operator"], "gaze");
  ASSERT_EQ(r.doc["trials"].size(), 2u);
  for (const char* key :
       {"seed", "success_rate", "finish_time_s", "topological_stability", "collisions",
        "min_clearance_m", "mean_speed", "speed_std", "max_speed", "first_seen_m"}) {
    for (const auto& t : r.doc["trials"]) EXPECT_TRUE(t.contains(key)) << key;
    if (std::string(key) != "seed") {
      EXPECT_TRUE(r.doc["summary"].contains(key)) << key;
    }
  }
  EXPECT_EQ(r.doc["trials"][0]["seed"], 5);
  EXPECT_EQ(r.doc["trials"][1]["seed"], 6);
  for (const auto& t : r.doc["trials"]) {
    EXPECT_EQ(t["success_rate"], 1.0) << t.dump();
    EXPECT_EQ(t["collisions"], 0);
    EXPECT_TRUE(t["finished"].get<bool>());
    EXPECT_GT(t["min_clearance_m"].get<double>(), 0.0);
    EXPECT_NEAR(t["mean_speed"].get<double>(), 1.2, 0.2);
    EXPECT_LT(t["finish_time_s"].get<double>(), 20.0);
    EXPECT_TRUE(t["first_seen_m"].empty());  // no surprise obstacle here
  }
  // The factor is reported (its size is a benchmark's business, not a unit test's: an ASan build
  // runs slower than real time).
  EXPECT_GT(r.doc["realtime_factor"].get<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(r.doc["realtime_factor"].get<double>()));
}

TEST(GpaEval, GivesTheSameNumbersForTheSameSeedAndRunsTheRcPilot) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string args =
      "--scenario " + scenario + " --operator rc --trials 1 --seed 3 --no-visibility";
  const EvalRun a = evalRun(dir, args), b = evalRun(dir, args);
  ASSERT_EQ(a.run.exit_code, 0) << a.run.err;
  ASSERT_EQ(b.run.exit_code, 0) << b.run.err;
  EXPECT_EQ(a.doc["operator"], "rc");
  EXPECT_FALSE(a.doc["visibility"].get<bool>());
  nlohmann::json ta = a.doc["trials"][0], tb = b.doc["trials"][0];
  for (const char* wall : {"wall_time_s", "mean_replan_ms", "max_replan_ms"}) {
    ta.erase(wall);
    tb.erase(wall);
  }
  EXPECT_EQ(ta, tb);
  EXPECT_GT(ta["planned"].get<int>(), 10);
}

TEST(GpaEval, RecordsEachTrialWithoutChangingIt) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string args = "--scenario " + scenario + " --trials 2 --seed 7";
  const EvalRun plain = evalRun(dir, args);
  const EvalRun recorded = evalRun(dir, args + " --record " + dir.path.string() + "/rec");
  ASSERT_EQ(plain.run.exit_code, 0) << plain.run.err;
  ASSERT_EQ(recorded.run.exit_code, 0) << recorded.run.err;
  for (int k = 0; k < 2; ++k) {
    nlohmann::json a = plain.doc["trials"][k], b = recorded.doc["trials"][k];
    for (const char* wall : {"wall_time_s", "mean_replan_ms", "max_replan_ms"}) {
      a.erase(wall);
      b.erase(wall);
    }
    EXPECT_EQ(a, b) << "recording changed trial " << k;
    // The file: whole, with what the runtime consumed and every replan.
    const std::filesystem::path file =
        dir.path / "rec" / ("trial-" + std::to_string(7 + k) + ".mcap");
    mcap::McapReader reader(file);
    std::map<std::uint16_t, std::string> topic;
    std::map<std::string, int> count;
    std::map<std::string, std::string> trial;
    mcap::ScanVisitor v;
    v.channel = [&](const mcap::Channel& c) { topic[c.id] = c.topic; };
    v.message = [&](const mcap::Message& m) { ++count[topic[m.channel_id]]; };
    v.metadata = [&](const mcap::Metadata& m) {
      if (m.name == "trial") trial = m.metadata;
    };
    const mcap::ScanResult r = reader.scan(v);
    ASSERT_FALSE(r.fault) << mcap::describe(*r.fault);
    EXPECT_EQ(trial["seed"], std::to_string(7 + k));
    EXPECT_EQ(trial["operator"], "gaze");
    EXPECT_EQ(count["/plan/stats"], b["replans"].get<int>());
    const double sim = b["sim_time_s"].get<double>();
    EXPECT_NEAR(count["/input/vehicle"], sim * 100.0, 2.0);  // every tick
    EXPECT_NEAR(count["/input/depth"], sim * 10.0, 2.0);
    EXPECT_EQ(count["/input/depth"], count["/input/depth_pose"]);
    EXPECT_GT(count["/input/gaze"], 100);
    EXPECT_GT(count["/input/throttle"], 100);
  }
}

// --snapshots: every K-th replan saved as gpa-server saves one; the trial is unchanged, and
// gpa-plan, given a snapshot, comes to the status the trial's replan had (its replans CSV).
TEST(GpaEval, SavesReplanSnapshotsThatGpaPlanReplansAlike) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string args = "--scenario " + scenario + " --trials 1 --seed 8";
  const std::string snapshots = dir.path.string() + "/snapshots";
  const EvalRun plain = evalRun(dir, args);
  const EvalRun saved =
      evalRun(dir, args + " --snapshots " + snapshots + " --snapshot-every 25 --trace-dir " +
                       dir.path.string() + "/traces");
  ASSERT_EQ(plain.run.exit_code, 0) << plain.run.err;
  ASSERT_EQ(saved.run.exit_code, 0) << saved.run.err;
  nlohmann::json a = plain.doc["trials"][0], b = saved.doc["trials"][0];
  for (const char* wall : {"wall_time_s", "mean_replan_ms", "max_replan_ms"}) {
    a.erase(wall);
    b.erase(wall);
  }
  EXPECT_EQ(a, b) << "saving snapshots changed the trial";
  const int replans = b["replans"].get<int>();
  ASSERT_GE(replans, 50);
  // The replans CSV: t,status,... per replan, in order.
  std::vector<std::pair<double, std::string>> rows;
  {
    std::istringstream csv(readTextFile(dir.path.string() + "/traces/replans-8.csv"));
    std::string line;
    std::getline(csv, line);  // the header
    while (std::getline(csv, line)) {
      const std::size_t c1 = line.find(','), c2 = line.find(',', c1 + 1);
      rows.emplace_back(std::stod(line.substr(0, c1)), line.substr(c1 + 1, c2 - c1 - 1));
    }
  }
  ASSERT_EQ(static_cast<int>(rows.size()), replans);
  int checked = 0;
  for (int n = 25; n <= replans; n += 25) {
    char stem[32];
    std::snprintf(stem, sizeof stem, "/two_rings-8-r%04d", n);
    const std::string problem = snapshots + stem + ".json";
    for (const char* part : {".json", "-depth.png", "-voxels.gz"})
      ASSERT_TRUE(std::filesystem::exists(snapshots + stem + part)) << stem << part;
    const nlohmann::json doc = nlohmann::json::parse(readTextFile(problem));
    EXPECT_NEAR(doc["time"].get<double>(), rows[n - 1].first, 1e-6) << stem;
    const PlanRun replayed = runCommand(GPA_PLAN_EXE, "'" + problem + "'");
    ASSERT_EQ(replayed.exit_code, 0) << replayed.err;
    EXPECT_EQ(nlohmann::json::parse(replayed.out)["status"], rows[n - 1].second) << stem;
    ++checked;
  }
  EXPECT_EQ(checked, replans / 25);
  EXPECT_FALSE(std::filesystem::exists(snapshots + "/two_rings-8-r0024.json"));
}

TEST(GpaEval, NamesWhatIsWrongWithItsArguments) {
  TempDir dir;
  struct Case {
    std::string args, message;
  };
  const Case cases[] = {
      {"", "--scenario is required"},
      {"--scenario nowhere", "nowhere"},
      {"--scenario " + dir.path.string() + "/missing.json", "missing.json"},
      {"--scenario racing --operator joystick", "unknown operator \"joystick\""},
      {"--scenario racing --trials 0", "--trials: expected a whole number in [1, 1000000], got 0"},
      {"--scenario racing --shard 1", "--shard: expected K/N, got \"1\""},
      {"--scenario racing --shard 3/3", "--shard: expected a whole number in [0, 2], got 3"},
      {"--scenario racing --trials two", "--trials: expected a number, got \"two\""},
      {"--scenario racing --desired-speed -1", "--desired-speed: must be positive"},
      {"--scenario racing --desired-speed 5", "above the throttle's maximum"},
      {"--scenario racing --desired-speed nan", "--desired-speed: expected a number"},
      {"--scenario racing --frobnicate", "unknown argument \"--frobnicate\""},
      {"--scenario racing --seed", "--seed: needs a value"},
      {"--scenario racing --depth-rate 0", "--depth-rate: must lie in (0, 100] Hz"},
      {"--scenario racing --trace-dir " + dir.path.string() + "/file.txt/sub",
       "--trace-dir " + dir.path.string() + "/file.txt/sub"},
      {"--scenario racing --snapshots " + dir.path.string() + "/file.txt/sub",
       "--snapshots " + dir.path.string() + "/file.txt/sub"},
      {"--scenario racing --snapshot-every 0",
       "--snapshot-every: expected a whole number in [1, 1000000], got 0"},
      {"--scenario racing --snapshot-every 5",
       "--snapshot-every: saves nothing without --snapshots DIR"},
  };
  std::ofstream(dir.path / "file.txt") << "a file, not a folder";
  for (const Case& c : cases) {
    const PlanRun r = runCommand(GPA_EVAL_EXE, c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
  }
  // An unknown scenario name lists the ones there are.
  const PlanRun r = runCommand(GPA_EVAL_EXE, "--scenario nowhere");
  EXPECT_NE(r.err.find("racing"), std::string::npos) << r.err;
}

// The operators' file: the shipped one is the defaults; a changed budget is flown and reported,
// and a bad file is refused naming the field.
TEST(GpaEval, FliesWithTheOperatorConfigItIsGivenAndReportsIt) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string base = "--scenario " + scenario + " --operator rc --trials 1 --seed 4";
  const EvalRun defaults = evalRun(dir, base);
  ASSERT_EQ(defaults.run.exit_code, 0) << defaults.run.err;
  const EvalRun shipped =
      evalRun(dir, base + " --operator-config " GPA_SOURCE_DIR "/assets/config/operators.json");
  ASSERT_EQ(shipped.run.exit_code, 0) << shipped.run.err;
  EXPECT_EQ(shipped.doc["run"]["operator_config"], defaults.doc["run"]["operator_config"]);
  EXPECT_EQ(shipped.doc["trials"][0]["finish_time_s"], defaults.doc["trials"][0]["finish_time_s"]);
  EXPECT_NE(defaults.run.out.find("operator error budget (both kinds): direction 1.00 deg "
                                  "wandering (0.80 s) + 1.00 deg jitter, reaction 0.22 s"),
            std::string::npos)
      << defaults.run.out;

  const std::string file = dir.path.string() + "/operators.json";
  std::ofstream(file) << R"({"budget": {"direction_jitter_deg": 3.0, "lag_s": 0.4}})";
  const EvalRun changed = evalRun(dir, base + " --operator-config " + file);
  ASSERT_EQ(changed.run.exit_code, 0) << changed.run.err;
  const nlohmann::json& b = changed.doc["run"]["operator_config"]["budget"];
  EXPECT_EQ(b["direction_jitter_deg"], 3.0);
  EXPECT_EQ(b["lag_s"], 0.4);
  EXPECT_EQ(b["reaction_s"], 0.22);  // what the file leaves out keeps its default
  EXPECT_NE(changed.run.out.find("+ 3.00 deg jitter, reaction 0.22 s, lag 0.40 s"),
            std::string::npos)
      << changed.run.out;
  EXPECT_NE(changed.doc["trials"][0]["finish_time_s"], defaults.doc["trials"][0]["finish_time_s"]);

  struct Case {
    std::string text, message;
  };
  const Case cases[] = {
      {R"({"budget": {"lagg": 0.1}})", "budget.lagg: unknown field"},
      {R"({"budget": {"lag_s": -1}})", "budget.lag_s: must be positive"},
      {R"({"budget": {"lag_s": "slow"}})", "budget.lag_s: expected a number"},
      {R"({"eyes": {}})", "eyes: unknown field"},
      {R"({"budget": )", "operator config"},
  };
  for (const Case& c : cases) {
    std::ofstream(file) << c.text;
    const PlanRun r = runCommand(GPA_EVAL_EXE, base + " --operator-config " + file);
    EXPECT_EQ(r.exit_code, 2) << c.text;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.text << ": " << r.err;
    EXPECT_NE(r.err.find(file), std::string::npos) << r.err;
  }
  const PlanRun missing =
      runCommand(GPA_EVAL_EXE, base + " --operator-config " + dir.path.string() + "/none.json");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("none.json: cannot open operator config file"), std::string::npos)
      << missing.err;
}

// The printed summary line of a run ("summary: success ...").
std::string summaryLine(const std::string& out) {
  const std::size_t at = out.find("summary: ");
  return at == std::string::npos ? "" : out.substr(at, out.find('\n', at) - at);
}

TEST(GpaEval, TwoShardsMergedGiveTheSummaryOfOneRun) {
  TempDir dir;
  const std::string scenario = dir.path.string() + "/two_rings.json";
  std::ofstream(scenario) << kTwoRings;
  const std::string args = "--scenario " + scenario + " --trials 3 --seed 21 --jobs 1";
  const EvalRun whole = evalRun(dir, args);
  ASSERT_EQ(whole.run.exit_code, 0) << whole.run.err;
  std::vector<std::string> shards;
  for (int k = 0; k < 2; ++k) {
    const EvalRun part = evalRun(dir, args + " --shard " + std::to_string(k) + "/2");
    ASSERT_EQ(part.run.exit_code, 0) << part.run.err;
    EXPECT_NE(part.run.out.find("shard " + std::to_string(k) + "/2 of 3"), std::string::npos)
        << part.run.out;
    ASSERT_EQ(part.doc["trials"].size(), k == 0 ? 2u : 1u);  // trials 0 and 2; trial 1
    shards.push_back(dir.path.string() + "/shard-" + std::to_string(k) + ".json");
    std::ofstream(shards.back()) << part.doc.dump();
  }
  const std::string merged_json = dir.path.string() + "/merged.json";
  // Given in either order.
  const PlanRun merged =
      runCommand(GPA_EVAL_EXE, "merge " + shards[1] + " " + shards[0] + " --json " + merged_json);
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  const nlohmann::json doc = nlohmann::json::parse(readTextFile(merged_json));
  EXPECT_EQ(doc["summary"], whole.doc["summary"]);  // to the bit: JSON numbers round-trip
  EXPECT_EQ(summaryLine(merged.out), summaryLine(whole.run.out));
  EXPECT_FALSE(summaryLine(merged.out).empty());
  ASSERT_EQ(doc["trials"].size(), 3u);
  for (int k = 0; k < 3; ++k) {
    nlohmann::json a = doc["trials"][k], b = whole.doc["trials"][k];
    for (const char* wall : {"wall_time_s", "mean_replan_ms", "max_replan_ms"}) {
      a.erase(wall);
      b.erase(wall);
    }
    EXPECT_EQ(a, b) << "trial " << k;
  }
  EXPECT_EQ(doc["run"], whole.doc["run"]);

  // A shard missing, given twice, or of another run: refused, naming why.
  const PlanRun missing = runCommand(GPA_EVAL_EXE, "merge " + shards[0]);
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("shard 1/2 is missing"), std::string::npos) << missing.err;
  const PlanRun twice = runCommand(GPA_EVAL_EXE, "merge " + shards[0] + " " + shards[0]);
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("given twice"), std::string::npos) << twice.err;
  const EvalRun other = evalRun(dir, args + " --shard 1/2 --no-visibility");
  ASSERT_EQ(other.run.exit_code, 0) << other.run.err;
  const std::string other_json = dir.path.string() + "/other.json";
  std::ofstream(other_json) << other.doc.dump();
  const PlanRun mixed = runCommand(GPA_EVAL_EXE, "merge " + shards[0] + " " + other_json);
  EXPECT_EQ(mixed.exit_code, 2);
  EXPECT_NE(mixed.err.find("another run"), std::string::npos) << mixed.err;
  const std::string whole_json = dir.path.string() + "/whole.json";
  std::ofstream(whole_json) << whole.doc.dump();
  const PlanRun whole_run = runCommand(GPA_EVAL_EXE, "merge " + whole_json);
  EXPECT_EQ(whole_run.exit_code, 2);
  EXPECT_NE(whole_run.err.find("not a shard"), std::string::npos) << whole_run.err;
  const PlanRun bad = runCommand(GPA_EVAL_EXE, args + " --shard 2/2");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--shard"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace gpa::test
