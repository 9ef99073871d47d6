// Volunteer training (server/onboard/training): a program's validation names the field; practice
// runs come before trials, an aborted run is flown again, the program completes after its last
// trial; rows persist as JSON lines, read back by a new store, a line that cannot be read is
// reported with its number, skipped and kept in the file; nulls stay null; the CSV is RFC 4180
// (checked against hand-written text); the per-volunteer summary is over recorded trials only
// (means worked out by hand).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "server/onboard/training/training.hpp"

namespace gpa::training {
namespace {

namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("gpa_training_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string l; std::getline(s, l);) out.push_back(l);
  return out;
}

Program racing(const std::string& volunteer = "vol-01", int practice = 3, int trials = 3) {
  Program p;
  p.volunteer = volunteer;
  p.scenario = "racing";
  p.practice = practice;
  p.trials = trials;
  return p;
}

// A report as the session makes it: what a flight of racing measured.
session::FlightReport report(int flight, const std::string& end, int passed,
                             std::optional<double> finish) {
  session::FlightReport r;
  r.scenario = "racing";
  r.flight = flight;
  r.end = end;
  r.sim_time_s = finish ? *finish + 0.5 : 12.0;
  r.metrics.passed = passed;
  r.metrics.resolved = passed;
  r.metrics.total = 10;
  r.metrics.success_rate = passed / 10.0;
  r.metrics.finish_time_s = finish;
  r.metrics.topological_stability = 5.0;
  r.metrics.switches = 2;
  r.metrics.collisions = 1;
  r.metrics.min_clearance_m = 0.12;
  r.metrics.mean_speed = 1.4;
  r.metrics.mean_desired_speed = 1.5;
  r.metrics.max_speed = 1.9;
  return r;
}

const std::vector<std::string> kScenarios = {"forest", "indoor", "maze", "outdoor", "racing"};

TEST(TrainingProgram, BadProgramsGetMessagesNamingTheField) {
  struct Case {
    Program p;
    std::string expected;
  };
  std::vector<Case> cases;
  auto with = [](auto change) {
    Program p = racing();
    change(p);
    return p;
  };
  cases.push_back({with([](Program& p) { p.volunteer = ""; }),
                   "volunteer: must not be empty (1..64 characters of A-Z a-z 0-9 _ . -)"});
  cases.push_back({with([](Program& p) { p.volunteer = std::string(65, 'a'); }),
                   "volunteer: 65 characters, at most 64"});
  cases.push_back({with([](Program& p) { p.volunteer = "bad id"; }),
                   "volunteer: ' ' is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)"});
  cases.push_back({with([](Program& p) { p.volunteer = "../etc"; }),
                   "volunteer: '/' is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)"});
  cases.push_back({with([](Program& p) { p.volunteer = "a\nb"; }),
                   "volunteer: byte 0x0a is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)"});
  cases.push_back({with([](Program& p) { p.scenario = ""; }), "scenario: must not be empty"});
  cases.push_back({with([](Program& p) { p.scenario = "moon"; }),
                   "scenario: no scenario \"moon\" (forest, indoor, maze, outdoor, racing)"});
  cases.push_back({with([](Program& p) { p.practice = -1; }), "practice: -1 is outside 0..20"});
  cases.push_back({with([](Program& p) { p.trials = 21; }), "trials: 21 is outside 0..20"});
  cases.push_back({with([](Program& p) { p.practice = p.trials = 0; }),
                   "practice and trials: both 0, there is nothing to fly"});
  cases.push_back({with([](Program& p) { p.time_limit_s = -5.0; }),
                   "time_limit_s: must be a positive number of seconds, at most 86400 (a day)"});
  cases.push_back({with([](Program& p) { p.time_limit_s = std::nan(""); }),
                   "time_limit_s: must be a positive number of seconds, at most 86400 (a day)"});
  for (const Case& c : cases) EXPECT_EQ(validate(c.p, kScenarios), c.expected);
  EXPECT_EQ(validate(racing(std::string(64, 'Z')), kScenarios), "");
  EXPECT_EQ(validate(racing("A.b_c-9", 0, 1), kScenarios), "");

  Training t(freshDir("validation"));
  EXPECT_EQ(t.begin(with([](Program& p) { p.practice = -1; }), kScenarios),
            "practice: -1 is outside 0..20");
  EXPECT_FALSE(t.status().active);  // a refused program does not begin
}

TEST(TrainingProgram, PracticeComesFirstAbortedRunsAreFlownAgainAndTheLastTrialCompletes) {
  Training t(freshDir("progression"));
  EXPECT_EQ(t.startRun(0, 0), "no training program (training_begin first)");
  ASSERT_EQ(t.begin(racing("vol-01", 2, 1), kScenarios), "");
  TrainingStatus s = t.status();
  EXPECT_TRUE(s.active);
  EXPECT_FALSE(s.running);
  EXPECT_FALSE(s.complete);
  EXPECT_FALSE(s.current);
  ASSERT_TRUE(s.next);
  EXPECT_EQ(s.next->phase, "practice");
  EXPECT_EQ(s.next->index, 1);

  const std::uint64_t t0 = 1700000000123456789ull;  // 2023-11-14T22:13:20.123Z
  ASSERT_EQ(t.startRun(4, t0), "");
  EXPECT_EQ(t.startRun(5, t0), "practice 1 is running (training_abort to end it)");
  EXPECT_EQ(t.begin(racing(), kScenarios), "a run is running: abort it first");
  s = t.status();
  EXPECT_TRUE(s.running);
  EXPECT_FALSE(s.next);  // nothing comes next while a run flies
  EXPECT_FALSE(
      t.record(report(3, "finished", 10, 40.0)));  // another flight's report: not this run's
  EXPECT_FALSE(t.record(report(4, "running", 2, std::nullopt)));  // still flying: no end to record
  const auto first = t.record(report(4, "finished", 10, 40.0));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->phase, "practice");
  EXPECT_EQ(first->index, 1);
  EXPECT_EQ(first->end, "finished");
  EXPECT_EQ(first->started_at, "2023-11-14T22:13:20.123Z");
  EXPECT_EQ(first->flight, 4);
  EXPECT_EQ(describe(*first, racing("vol-01", 2, 1)),
            "practice 1 of 2: finished in 40.0 s, 10/10 passed");
  EXPECT_FALSE(t.record(report(4, "finished", 10, 40.0)));  // once only

  ASSERT_EQ(t.startRun(5, t0), "");
  const auto aborted = t.abort(report(5, "stopped", 3, std::nullopt));
  ASSERT_TRUE(aborted);
  EXPECT_EQ(aborted->end, "aborted");
  EXPECT_EQ(describe(*aborted, racing("vol-01", 2, 1)),
            "practice 2 of 2: aborted at 12.0 s, 3/10 passed");
  s = t.status();
  EXPECT_EQ(s.practice_done, 1);  // an aborted run does not count ...
  ASSERT_TRUE(s.next);
  EXPECT_EQ(s.next->phase, "practice");  // ... it comes again
  EXPECT_EQ(s.next->index, 2);
  ASSERT_TRUE(s.last);
  EXPECT_EQ(s.last->end, "aborted");

  ASSERT_EQ(t.startRun(6, t0), "");
  const auto timed_out = t.record(report(6, "time limit", 4, std::nullopt));
  ASSERT_TRUE(timed_out);
  EXPECT_EQ(timed_out->end, "time limit");
  EXPECT_EQ(t.next()->phase, "trial");
  EXPECT_EQ(t.next()->index, 1);

  ASSERT_EQ(t.startRun(7, t0), "");
  // A run aborted just after it had ended by itself keeps its real end.
  const auto trial = t.abort(report(7, "finished", 9, 35.0));
  ASSERT_TRUE(trial);
  EXPECT_EQ(trial->end, "finished");
  EXPECT_EQ(trial->phase, "trial");
  s = t.status();
  EXPECT_TRUE(s.complete);
  EXPECT_FALSE(s.next);
  EXPECT_EQ(s.trials_done, 1);
  EXPECT_EQ(s.practice_done, 2);
  EXPECT_EQ(t.startRun(8, t0),
            "the program is complete (1 trials recorded): training_end or training_begin");
  EXPECT_EQ(t.rows().size(), 4u);

  t.end();
  s = t.status();
  EXPECT_FALSE(s.active);
  EXPECT_FALSE(s.program);
  EXPECT_FALSE(s.complete);
  EXPECT_EQ(t.rows().size(), 4u);  // results stay
}

TEST(TrainingStore, RowsPersistAsJsonLinesAndAreReadBackByANewStore) {
  const fs::path dir = freshDir("persist") / "nested";  // created if missing
  {
    Training t(dir);
    ASSERT_EQ(t.begin(racing("anna", 1, 1), kScenarios), "");
    ASSERT_EQ(t.startRun(1, 0), "");
    ASSERT_TRUE(t.record(report(1, "finished", 10, 41.25)));
    ASSERT_EQ(t.begin(racing("ben", 0, 1), kScenarios), "");
    ASSERT_EQ(t.startRun(2, 1000000000ull), "");
    session::FlightReport empty = report(2, "time limit", 0, std::nullopt);
    empty.metrics.success_rate.reset();  // nothing to measure: stays null
    empty.metrics.topological_stability.reset();
    empty.metrics.min_clearance_m.reset();
    empty.metrics.mean_speed.reset();
    empty.metrics.mean_desired_speed.reset();
    ASSERT_TRUE(t.record(empty));
  }
  const std::vector<std::string> file = lines(readFile(dir / "training-results.jsonl"));
  ASSERT_EQ(file.size(), 2u);
  EXPECT_NE(file[1].find("\"success_rate\":null"), std::string::npos) << file[1];
  EXPECT_NE(file[1].find("\"finish_time_s\":null"), std::string::npos) << file[1];
  EXPECT_NE(file[1].find("\"started_at\":\"1970-01-01T00:00:01.000Z\""), std::string::npos)
      << file[1];

  Training again(dir);
  EXPECT_TRUE(again.loadWarnings().empty());
  const std::vector<ResultRow> rows = again.rows();
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].volunteer, "anna");
  EXPECT_EQ(rows[0].phase, "practice");
  EXPECT_EQ(rows[0].finish_time_s, 41.25);
  EXPECT_EQ(rows[0].passed, 10);
  EXPECT_EQ(rows[0].total, 10);
  EXPECT_EQ(rows[0].min_clearance_m, 0.12);
  EXPECT_EQ(rows[1].volunteer, "ben");
  EXPECT_EQ(rows[1].phase, "trial");
  EXPECT_EQ(rows[1].end, "time limit");
  EXPECT_FALSE(rows[1].success_rate);
  EXPECT_FALSE(rows[1].finish_time_s);
  EXPECT_FALSE(rows[1].mean_speed_mps);
  EXPECT_EQ(again.rows("ben").size(), 1u);
  EXPECT_EQ(resultRowJson(rows[0]), file[0]);  // the same line, byte for byte
  EXPECT_FALSE(again.status().active);         // programs are not persisted, results are
}

TEST(TrainingStore, ABadLineIsReportedWithItsNumberSkippedAndKeptInTheFile) {
  const fs::path dir = freshDir("corrupt");
  fs::create_directories(dir);
  Training writer(dir);
  ASSERT_EQ(writer.begin(racing("cara", 1, 1), kScenarios), "");
  ASSERT_EQ(writer.startRun(1, 0), "");
  const std::string good = resultRowJson(*writer.record(report(1, "finished", 10, 30.0)));
  std::string bad_phase = good;
  bad_phase.replace(bad_phase.find("\"practice\""), 10, "\"warmup\"");
  const std::string text = good + "\n{\"volunteer\":\"cara\",\"scen\n" + bad_phase + "\n\n" +
                           good;  // the last line cut short of its newline
  std::ofstream(dir / "training-results.jsonl", std::ios::binary | std::ios::trunc) << text;

  Training t(dir);
  ASSERT_EQ(t.loadWarnings().size(), 2u);
  EXPECT_EQ(t.loadWarnings()[0].rfind("training-results.jsonl:2: not JSON: ", 0), 0u)
      << t.loadWarnings()[0];
  EXPECT_EQ(t.loadWarnings()[1],
            "training-results.jsonl:3: phase: \"warmup\" is not one of practice, trial (skipped; "
            "the line stays in the file)");
  EXPECT_EQ(t.rows().size(), 2u);  // lines 1 and 5 (4 is blank)

  ASSERT_EQ(t.begin(racing("cara", 1, 1), kScenarios), "");
  ASSERT_EQ(t.startRun(2, 0), "");
  const auto added = t.record(report(2, "finished", 8, 33.0));
  ASSERT_TRUE(added);
  const std::string after = readFile(dir / "training-results.jsonl");
  EXPECT_EQ(after, text + "\n" + resultRowJson(*added) +
                       "\n");  // nothing rewritten; a newline before the new line
  Training reread(dir);
  EXPECT_EQ(reread.rows().size(), 3u);
  EXPECT_EQ(reread.loadWarnings().size(), 2u);
}

TEST(TrainingStore, AFolderThatCannotBeCreatedIsAClearError) {
  const fs::path dir = freshDir("blocked");
  fs::create_directories(dir);
  std::ofstream(dir / "file") << "x";
  try {
    Training t(dir / "file" / "results");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(
        std::string(e.what()).rfind(
            "cannot create the results folder " + (dir / "file" / "results").string() + ": ", 0),
        0u)
        << e.what();
  }
}

TEST(TrainingCsv, FieldsAreQuotedAsRfc4180Says) {
  EXPECT_EQ(csvField("plain"), "plain");
  EXPECT_EQ(csvField(""), "");
  EXPECT_EQ(csvField("a,b"), "\"a,b\"");
  EXPECT_EQ(csvField("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csvField("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csvField("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csvField("time limit"), "time limit");  // a space needs no quotes
}

TEST(TrainingCsv, RowsReadFromHandWrittenLinesExportAsHandWrittenCsv) {
  const fs::path dir = freshDir("csv");
  fs::create_directories(dir);
  std::ofstream(dir / "training-results.jsonl")
      << R"({"volunteer":"dan","scenario":"maze, \"dark\"","intent":"rc","perception_aware":false,"phase":"trial","index":2,)"
         R"("end":"finished","started_at":"2024-05-01T12:34:56.789Z","success_rate":null,"passed":0,"total":0,)"
         R"("topological_stability":null,"switches":0,"finish_time_s":31.5,"collisions":2,"min_clearance_m":-0.05,)"
         R"("first_seen_m":1.75,"first_seen_ids":["box,1","b\"2"],"first_seen_each_m":[1.75,null],"mean_speed_mps":1.25,)"
         R"("mean_desired_speed_mps":1.5,"max_speed_mps":2,"sim_time_s":32,"flight":7,)"
         R"("recording":"20240501-123456-maze-flight7.mcap"})"
         "\n"
         R"({"volunteer":"eve","scenario":"racing","intent":"gaze","perception_aware":true,"phase":"practice","index":1,)"
         R"("end":"aborted","started_at":"2024-05-01T13:00:00.000Z","success_rate":0.2,"passed":2,"total":10,)"
         R"("topological_stability":null,"switches":0,"finish_time_s":null,"collisions":0,"min_clearance_m":0.5,)"
         R"("first_seen_m":null,"first_seen_ids":[],"first_seen_each_m":[],"mean_speed_mps":null,)"
         R"("mean_desired_speed_mps":null,"max_speed_mps":0.75,"sim_time_s":9.5,"flight":8})"
         "\n";
  Training t(dir);
  ASSERT_TRUE(t.loadWarnings().empty()) << t.loadWarnings()[0];
  const std::string header =
      "volunteer,scenario,intent,perception_aware,phase,index,end,started_at,success_rate,passed,"
      "total,topological_stability,"
      "switches,finish_time_s,collisions,min_clearance_m,first_seen_m,first_seen_ids,mean_speed_"
      "mps,mean_desired_speed_mps,"
      "max_speed_mps,sim_time_s,flight,recording\r\n";
  const std::string dan =
      "dan,\"maze, "
      "\"\"dark\"\"\",rc,false,trial,2,finished,2024-05-01T12:34:56.789Z,,0,0,,0,31.5,2,-0.05,1.75,"
      "\"box,1;b\"\"2\","
      "1.25,1.5,2.0,32.0,7,20240501-123456-maze-flight7.mcap\r\n";
  const std::string eve =
      "eve,racing,gaze,true,practice,1,aborted,2024-05-01T13:00:00.000Z,0.2,2,10,,0,,0,0.5,,,,,0."
      "75,9.5,8,\r\n";  // (an older row: no recording)
  EXPECT_EQ(t.csv(), header + dan + eve);
  EXPECT_EQ(t.csv("eve"), header + eve);
  EXPECT_EQ(t.csv("nobody"), header);
}

TEST(TrainingSummary, TrialsOnlyNullsLeftOutMeansByHand) {
  const fs::path dir = freshDir("summary");
  Training t(dir);
  auto run = [&](const Program& p, int flight, session::FlightReport r, bool abort = false) {
    ASSERT_EQ(t.startRun(flight, 0), "");
    r.flight = flight;
    ASSERT_TRUE(abort ? t.abort(r) : t.record(r));
    (void)p;
  };
  const Program fay = racing("fay", 1, 3);
  ASSERT_EQ(t.begin(fay, kScenarios), "");
  session::FlightReport practice = report(0, "finished", 10, 20.0);
  practice.metrics.collisions = 7;  // practice: not in the summary
  run(fay, 1, practice);
  session::FlightReport a = report(0, "finished", 10, 40.0);
  a.metrics.topological_stability = 4.0;
  a.metrics.first_seen_m = {2.0, 3.0};
  a.metrics.first_seen_ids = {"s1", "s2"};
  run(fay, 2, a);
  session::FlightReport aborted = report(0, "stopped", 1, std::nullopt);
  aborted.metrics.collisions = 5;  // aborted: not in the summary
  run(fay, 3, aborted, true);
  session::FlightReport b = report(0, "time limit", 6, std::nullopt);
  b.metrics.topological_stability.reset();  // left out of the stability mean
  b.metrics.collisions = 2;
  b.metrics.first_seen_m = {std::nullopt, std::nullopt};
  b.metrics.first_seen_ids = {"s1", "s2"};
  run(fay, 4, b);
  session::FlightReport c = report(0, "finished", 8, 50.0);
  c.metrics.topological_stability = 8.0;
  c.metrics.first_seen_m = {std::nullopt, 1.0};
  c.metrics.first_seen_ids = {"s1", "s2"};
  run(fay, 5, c);
  EXPECT_TRUE(t.status().complete);
  const Program gus = racing("gus", 1, 1);
  ASSERT_EQ(t.begin(gus, kScenarios), "");
  run(gus, 6, report(0, "finished", 10, 22.0));  // practice only

  const std::vector<ResultRow> rows = t.rows("fay");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[1].first_seen_m, 2.0);  // the minimum over the surprise obstacles
  EXPECT_FALSE(rows[3].first_seen_m);    // none seen: null
  EXPECT_EQ(rows[4].first_seen_m, 1.0);
  EXPECT_EQ(rows[4].first_seen_each_m.size(), 2u);
  EXPECT_FALSE(rows[4].first_seen_each_m[0]);

  const std::vector<VolunteerSummary> all = t.summary();
  ASSERT_EQ(all.size(), 2u);
  const VolunteerSummary& f = all[0];
  EXPECT_EQ(f.volunteer, "fay");
  EXPECT_EQ(f.trials, 3);
  EXPECT_EQ(f.aborted, 1);
  EXPECT_DOUBLE_EQ(*f.success_rate_mean, (1.0 + 0.6 + 0.8) / 3.0);
  EXPECT_DOUBLE_EQ(*f.stability_mean, (4.0 + 8.0) / 2.0);
  EXPECT_EQ(f.finished, 2);
  EXPECT_DOUBLE_EQ(*f.finish_time_mean_s, (40.0 + 50.0) / 2.0);
  EXPECT_EQ(f.collisions_total, 1 + 2 + 1);
  EXPECT_DOUBLE_EQ(*f.first_seen_mean_m, (2.0 + 1.0) / 2.0);
  const VolunteerSummary& g = all[1];
  EXPECT_EQ(g.volunteer, "gus");
  EXPECT_EQ(g.trials, 0);
  EXPECT_FALSE(g.success_rate_mean);  // no trial: null, not 0
  EXPECT_FALSE(g.finish_time_mean_s);
  EXPECT_EQ(t.summary("gus").size(), 1u);
}

TEST(TrainingTime, IsoUtcOfKnownInstants) {
  EXPECT_EQ(isoUtc(0), "1970-01-01T00:00:00.000Z");
  EXPECT_EQ(isoUtc(951782400999999999ull), "2000-02-29T00:00:00.999Z");  // a leap day
  EXPECT_EQ(isoUtc(1700000000123456789ull), "2023-11-14T22:13:20.123Z");
}

}  // namespace
}  // namespace gpa::training
