// gpa-bench-check on hand-written reports: the fastest repetition is the one judged, a same-run
// comparison gates and an absolute budget only with --strict, BM_MachineSpeed scales the budgets
// without a peer, the replan group gates on its snapshots having replanned, and a missing
// benchmark or an unreadable report fails.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct BenchRun {
  std::string name;
  double real_ms;
  double cpu_ms = -1.0;
  std::string extra = "";  // more JSON fields, e.g. ", \"per_piece\": 3e-7"
};

struct Result {
  int status;
  std::string out;
};

std::string report(const std::vector<BenchRun>& runs) {
  std::ostringstream s;
  s << "{\"context\": {}, \"benchmarks\": [";
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const BenchRun& r = runs[i];
    s << (i ? "," : "") << "{\"name\": \"" << r.name << "\", \"run_name\": \"" << r.name
      << "\", \"run_type\": \"iteration\", \"repetitions\": 3, \"real_time\": " << r.real_ms
      << ", \"cpu_time\": " << (r.cpu_ms < 0 ? r.real_ms : r.cpu_ms) << ", \"time_unit\": \"ms\""
      << r.extra << "}";
  }
  // An aggregate the checker must ignore: it recomputes from the repetitions.
  s << ",{\"name\": \"" << runs.front().name << "_median\", \"run_name\": \"" << runs.front().name
    << "\", \"run_type\": \"aggregate\", \"aggregate_name\": \"median\", \"real_time\": 1e9, "
       "\"cpu_time\": 1e9, "
       "\"time_unit\": \"ms\"}]}";
  return s.str();
}

Result check(const std::string& json, const std::string& flags = "") {
  const fs::path dir =
      fs::temp_directory_path() / ("gpa-bench-check-test-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path in = dir / "report.json", out = dir / "out.txt";
  std::ofstream(in) << json;
  const std::string cmd = std::string(GPA_BENCH_CHECK) + " " + flags + " " + in.string() + " > " +
                          out.string() + " 2>&1";
  const int raw = std::system(cmd.c_str());
  std::ifstream o(out);
  std::stringstream text;
  text << o.rdbuf();
  return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text.str()};
}

double referenceMs() {
  const std::string cmd = std::string(GPA_BENCH_CHECK) + " --print-reference";
  FILE* p = ::popen(cmd.c_str(), "r");
  char name[128];
  double ms = -1.0, found = -1.0;
  while (std::fscanf(p, "%127s %lf", name, &ms) == 2) {
    if (std::string(name) == "BM_MachineSpeed") found = ms;
  }
  ::pclose(p);
  return found;
}

// The ESDF group: ours at `ours` ms (fastest of three), DynamicEDT3D at `peer` ms.
std::vector<BenchRun> esdf(double ours, double peer) {
  const std::string err = ", \"max_abs_err_m\": 0.0";
  return {{"BM_EsdfRefresh", ours * 1.5, -1, err},  {"BM_EsdfRefresh", ours, -1, err},
          {"BM_EsdfRefresh", ours * 3.0, -1, err},  {"BM_DynamicEdt3dReference", peer},
          {"BM_DynamicEdt3dReference", peer * 1.2}, {"BM_DynamicEdt3dReference", peer * 2.0}};
}

TEST(CheckBudgets, SameRunRatioGatesOnFastestRepetitions) {
  // Fastest: ours 4 ms, peer 20 ms -> 5x (>= 3x): passes, though the medians (6 and 24 ms)
  // would also pass and the slowest (12 ms) would be over the 10 ms absolute budget.
  const Result r = check(report(esdf(4.0, 20.0)));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("5.0x slower"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("budgets: 2 passed, 0 failed"), std::string::npos) << r.out;
}

TEST(CheckBudgets, PeerTooCloseFails) {
  const Result r = check(report(esdf(8.0, 16.0)));  // 2x < 3x
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("FAIL   DynamicEDT3D on the same grid is 2.0x slower"), std::string::npos)
      << r.out;
}

TEST(CheckBudgets, AbsoluteBudgetGatesOnlyWhenStrict) {
  const std::string slow = report(esdf(12.0, 60.0));  // 5x the peer, but 12 ms > 10 ms
  const Result relaxed = check(slow);
  EXPECT_EQ(relaxed.status, 0) << relaxed.out;
  EXPECT_NE(relaxed.out.find("abs   over"), std::string::npos) << relaxed.out;
  const Result strict = check(slow, "--strict");
  EXPECT_EQ(strict.status, 1) << strict.out;
  EXPECT_NE(strict.out.find("FAIL   BM_EsdfRefresh: 12.00 ms"), std::string::npos) << strict.out;
  EXPECT_NE(strict.out.find("budgets (strict): 2 passed, 1 failed"), std::string::npos)
      << strict.out;
}

TEST(CheckBudgets, MachineSpeedScalesBudgetsWithoutPeer) {
  const double nominal = referenceMs();
  ASSERT_GT(nominal, 0.0);
  auto topology = [&](double kernel_factor, double scene_ms) {
    std::vector<BenchRun> runs = {{"BM_MachineSpeed/real_time", nominal * kernel_factor},
                                  {"BM_MachineSpeed/real_time", nominal * kernel_factor * 1.4}};
    for (int s = 0; s < 5; ++s)
      runs.push_back({"BM_TopologicalPath/" + std::to_string(s), scene_ms});
    return report(runs);
  };
  // A machine 1.5x slower than the reference: 5.2 ms is within 4 ms x 1.5.
  const Result busy = check(topology(1.5, 5.2));
  EXPECT_EQ(busy.status, 0) << busy.out;
  EXPECT_NE(busy.out.find("1.50x the reference machine"), std::string::npos) << busy.out;
  // On a machine as fast as the reference, 4.2 ms is within the ratio's noise; 5.2 ms is over.
  const Result noise = check(topology(1.0, 4.2));
  EXPECT_EQ(noise.status, 0) << noise.out;
  const Result quiet = check(topology(1.0, 5.2));
  EXPECT_EQ(quiet.status, 1) << quiet.out;
  EXPECT_NE(quiet.out.find("budgets: 0 passed, 5 failed"), std::string::npos) << quiet.out;
}

TEST(CheckBudgets, MissingPeerFailsNamingIt) {
  std::vector<BenchRun> runs = esdf(4.0, 20.0);
  runs.resize(3);  // no DynamicEDT3D
  const Result r = check(report(runs));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("BM_DynamicEdt3dReference is missing from the report"), std::string::npos)
      << r.out;
}

// The replan group: the fastest repetition's percentiles are judged against the absolute budgets
// (1.5 ms p50, 5 ms p99), which gate only with --strict; a scenario whose snapshots did not
// replan (the benchmark skipped with an error) or that is missing fails.
TEST(CheckBudgets, ReplansGateOnRunningAndTheirTimesOnlyWhenStrict) {
  auto replan = [](const std::string& scenario, double p50, double p99, const std::string& more) {
    char extra[256];
    std::snprintf(extra, sizeof extra,
                  ", \"all_p50\": %g, \"all_p99\": %g, \"esdf_p50\": 0.5, \"esdf_p99\": 0.9, "
                  "\"snapshots\": 24, \"failed_pct\": 2.5%s",
                  p50, p99, more.c_str());
    return BenchRun{"BM_ReplanRecorded/" + scenario + "/iterations:10/manual_time", p50, -1, extra};
  };
  // Fastest repetition of the forest: p50 1.2 ms, p99 4.0 ms (the other 2.0 / 9.0).
  const std::vector<BenchRun> within = {replan("forest", 2.0, 9.0, ""),
                                        replan("forest", 1.2, 4.0, ""),
                                        replan("racing", 1.0, 3.0, "")};
  // (with the NaN Google Benchmark writes for an aggregate's coefficient of variation of 0 / 0)
  std::string text = report(within);
  text.insert(text.rfind(']'),
              ", {\"name\": \"BM_ReplanRecorded/forest_cv\", \"run_name\": "
              "\"BM_ReplanRecorded/forest\", \"run_type\": \"aggregate\", "
              "\"failed_pct\": NaN}");
  const Result r = check(text, "--strict");
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("PASS   BM_ReplanRecorded/forest: one replan, all stages, p50 1.20 ms"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("esdf 0.50 / 0.90; failed 2.5 %"), std::string::npos) << r.out;

  const std::vector<BenchRun> slow = {replan("forest", 7.5, 14.0, ""),
                                      replan("racing", 5.0, 15.0, "")};
  const Result relaxed = check(report(slow));
  EXPECT_EQ(relaxed.status, 0) << relaxed.out;
  EXPECT_NE(relaxed.out.find("abs   over   BM_ReplanRecorded/forest: one replan, all stages, p50 "
                             "7.50 ms (budget 1.5)"),
            std::string::npos)
      << relaxed.out;
  EXPECT_NE(relaxed.out.find("budgets: 2 passed, 0 failed"), std::string::npos) << relaxed.out;
  EXPECT_EQ(check(report(slow), "--strict").status, 1);

  const std::vector<BenchRun> broken = {
      replan("forest", 1.0, 2.0, ""),
      {"BM_ReplanRecorded/racing", 0.0, -1,
       ", \"error_occurred\": true, \"error_message\": \"racing-101-r0030.json: no such file\""}};
  const Result failed = check(report(broken));
  EXPECT_EQ(failed.status, 1) << failed.out;
  EXPECT_NE(
      failed.out.find("FAIL   BM_ReplanRecorded/racing: not replanned: racing-101-r0030.json"),
      std::string::npos)
      << failed.out;
  const Result missing = check(report({replan("forest", 1.0, 2.0, "")}));
  EXPECT_EQ(missing.status, 1) << missing.out;
  EXPECT_NE(missing.out.find("BM_ReplanRecorded/racing is missing from the report"),
            std::string::npos)
      << missing.out;
}

TEST(CheckBudgets, UnreadableReportsAreErrors) {
  EXPECT_EQ(check("{\"benchmarks\": [").status, 2);
  const Result none = check(report({{"BM_Unbudgeted", 1.0}}));
  EXPECT_EQ(none.status, 2) << none.out;
  EXPECT_NE(none.out.find("hold no"), std::string::npos) << none.out;
  const Result missing = check("", "/nonexistent/report.json");
  EXPECT_EQ(missing.status, 2) << missing.out;
}

}  // namespace
