// gpa-eval: headless trials of a scenario with a simulated operator, as fast as the CPU allows
// (server/README.md, gpa-eval). Trials are spread over the cores (one thread each, --jobs; the last
// ones borrow the idle cores for rendering and the ESDF); each is deterministic for its
// seed (seed + trial index), so the table and the JSON are the same on every run but for the wall
// times.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/files/optimizer_config_io.hpp"
#include "server/offline/eval/eval_report.hpp"
#include "server/offline/eval/experiment.hpp"
#include "server/offline/eval/operator_config_io.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/offline/eval/trial_pool.hpp"
#include "server/offline/plan/plan_io.hpp"

namespace {

constexpr const char* kUsage =
    "usage: gpa-eval --scenario NAME|FILE [--operator gaze|rc] [--operator-config FILE]\n"
    "                [--planner minco|bspline]\n"
    "                [--trials N] [--seed S]\n"
    "                [--desired-speed V] [--no-visibility] [--json FILE] [--jobs J]\n"
    "                [--config FILE] [--world-seed W] [--time-limit S] [--depth-rate HZ]\n"
    "                [--trace-dir DIR] [--record DIR] [--snapshots DIR [--snapshot-every K]]\n"
    "                [--shard K/N] [--quiet]\n"
    "       gpa-eval merge SHARD.json... [--json FILE]\n"
    "       gpa-eval experiment speed|racing|maze|visibility|indoor|outdoor [--seeds N]\n"
    "                [--seed S] [--jobs J] [--out DIR] [--operator-config FILE] [--time-limit S]\n"
    "                [--quiet]\n"
    "Flies N trials of the scenario (a name from assets/scenarios or a .json file) with a "
    "simulated\n"
    "operator through the whole onboard pipeline, headless and faster than real time, and prints "
    "the\n"
    "ground-truth metrics per trial and averaged. Trial k uses seed S + k (the operator, the "
    "depth\n"
    "noise); --world-seed reseeds the scenario's generators (forest). --config: a planner config\n"
    "(assets/config/planner.json's format). --operator-config: the simulated operators' config\n"
    "(assets/config/operators.json's format; its \"budget\" is the error budget both kinds share,\n"
    "printed with every report). --no-visibility turns J_vis off. --depth-rate: the\n"
    "simulated depth camera's frame rate (default 10 Hz). --jobs: trials run\n"
    "side by side (default: the number of cores). --trace-dir: one CSV per trial "
    "(trial-<seed>.csv) of\n"
    "the 100 Hz trace: time, position, velocity, speed, desired speed, flying, yaw, true "
    "clearance;\n"
    "and replans-<seed>.csv, one line per replan: time, status, reason, milliseconds, iterations,\n"
    "the local target's range, the desired speed, the warm-start legs replaced by A* and the\n"
    "waypoints moved out of the drone's radius.\n"
    "--record: one MCAP file per trial (trial-<seed>.mcap): what the runtime consumed and\n"
    "commanded, every replan's statistics, the trial's metadata and the scenario file.\n"
    "--snapshots: every K-th replan (default 20) saved as gpa-server saves a replan snapshot,\n"
    "gpa-plan's replan problem (<scenario>-<seed>-r<replan>.json and -depth.png).\n"
    "--shard K/N: fly only trials K, K+N, K+2N, ... of the N trials (0 <= K < N), for a job array\n"
    "of N tasks; gpa-eval merge reads the shards' --json files (all N of one run) and prints and\n"
    "writes what one run of all the trials would, the same summary to the bit.\n"
    "experiment: one of the paper's experiments with its baseline, N seeds per arm (default 10,\n"
    "from 101): each metric per arm with a 95 % confidence interval, the difference, the paper's\n"
    "result beside it; data.json and SVG plots in --out (default experiment-NAME).\n";

struct Options {
  std::string scenario;
  gpa::sim::OperatorKind kind = gpa::sim::OperatorKind::kGaze;
  std::string operator_config;
  bool bspline = false;
  int trials = 1;
  std::uint32_t seed = 1;
  std::optional<double> desired_speed;
  bool visibility = true;
  std::string json;
  int jobs = 0;
  std::string config;
  std::optional<std::uint32_t> world_seed;
  std::optional<double> time_limit;
  std::optional<double> depth_rate;
  std::string trace_dir;
  std::string record_dir;
  std::string snapshot_dir;
  std::optional<int> snapshot_every;  // default 20; only with snapshot_dir
  int shard = 0, shards = 1;          // --shard K/N
  bool quiet = false;
};

[[noreturn]] void usageError(const std::string& message) {
  std::cerr << "gpa-eval: " << message << "\n" << kUsage;
  std::exit(2);
}

double parseNumber(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(v))
    usageError(flag + ": expected a number, got \"" + text + "\"");
  return v;
}

long parseInteger(const std::string& flag, const std::string& text, long min, long max) {
  const double v = parseNumber(flag, text);
  if (v != std::floor(v) || v < static_cast<double>(min) || v > static_cast<double>(max)) {
    usageError(flag + ": expected a whole number in [" + std::to_string(min) + ", " +
               std::to_string(max) + "], got " + text);
  }
  return static_cast<long>(v);
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    } else if (a == "--scenario") {
      o.scenario = value();
    } else if (a == "--operator") {
      try {
        o.kind = gpa::sim::operatorKindFromString(value());
      } catch (const std::invalid_argument& e) {
        usageError(std::string("--operator: ") + e.what());
      }
    } else if (a == "--operator-config") {
      o.operator_config = value();
    } else if (a == "--planner") {
      const std::string p = value();
      if (p != "minco" && p != "bspline")
        usageError("--planner: expected minco or bspline, got \"" + p + "\"");
      o.bspline = p == "bspline";
    } else if (a == "--trials") {
      o.trials = static_cast<int>(parseInteger(a, value(), 1, 1000000));
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint32_t>(parseInteger(a, value(), 0, 4000000000L));
    } else if (a == "--desired-speed") {
      o.desired_speed = parseNumber(a, value());
      if (!(*o.desired_speed > 0.0)) usageError("--desired-speed: must be positive");
    } else if (a == "--no-visibility") {
      o.visibility = false;
    } else if (a == "--json") {
      o.json = value();
    } else if (a == "--jobs") {
      o.jobs = static_cast<int>(parseInteger(a, value(), 1, 256));
    } else if (a == "--config") {
      o.config = value();
    } else if (a == "--world-seed") {
      o.world_seed = static_cast<std::uint32_t>(parseInteger(a, value(), 0, 4000000000L));
    } else if (a == "--time-limit") {
      o.time_limit = parseNumber(a, value());
      if (!(*o.time_limit > 0.0)) usageError("--time-limit: must be positive");
    } else if (a == "--depth-rate") {
      o.depth_rate = parseNumber(a, value());
      if (!(*o.depth_rate > 0.0 && *o.depth_rate <= 100.0))
        usageError("--depth-rate: must lie in (0, 100] Hz");
    } else if (a == "--trace-dir") {
      o.trace_dir = value();
    } else if (a == "--record") {
      o.record_dir = value();
    } else if (a == "--snapshots") {
      o.snapshot_dir = value();
    } else if (a == "--snapshot-every") {
      o.snapshot_every = static_cast<int>(parseInteger(a, value(), 1, 1000000));
    } else if (a == "--shard") {
      const std::string v = value();
      const std::size_t slash = v.find('/');
      if (slash == std::string::npos) usageError("--shard: expected K/N, got \"" + v + "\"");
      o.shards = static_cast<int>(parseInteger(a, v.substr(slash + 1), 1, 100000));
      o.shard = static_cast<int>(parseInteger(a, v.substr(0, slash), 0, o.shards - 1));
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      usageError("unknown argument \"" + a + "\"");
    }
  }
  if (o.scenario.empty()) usageError("--scenario is required");
  if (o.snapshot_every && o.snapshot_dir.empty())
    usageError("--snapshot-every: saves nothing without --snapshots DIR");
  return o;
}

// The trace as CSV, with the true clearance (surface to surface, m) at every sample.
bool writeTrace(const std::string& path, const gpa::eval::TrialResult& r,
                const gpa::sim::World& world, double radius) {
  std::ofstream out(path);
  out << "t,x,y,z,vx,vy,vz,speed,desired_speed,flying,yaw,clearance\n";
  char line[256];
  for (const gpa::eval::TraceSample& s : r.trace.samples) {
    const double clearance = world.signedDistance(s.position).distance - radius;
    std::snprintf(line, sizeof line, "%.2f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.3f,%d,%.4f,%.4f\n",
                  s.t, s.position.x(), s.position.y(), s.position.z(), s.velocity.x(),
                  s.velocity.y(), s.velocity.z(), s.velocity.norm(), s.desired_speed,
                  s.flying ? 1 : 0, s.yaw, clearance);
    out << line;
  }
  return static_cast<bool>(out);
}

bool writeReplans(const std::string& path, const gpa::eval::TrialResult& r) {
  std::ofstream out(path);
  out << "t,status,reason,esdf_ms,intent_ms,optimize_ms,iterations,restarts,target_range,desired_"
         "speed,searched_legs,moved_waypoints,"
         "target_moved,target_passed,head_clearance,min_clearance,cpu_ms\n";
  char line[192];
  for (const gpa::runtime::ReplanRecord& p : r.stats.history) {
    std::string reason = p.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    std::snprintf(line, sizeof line, "%.2f,%s,", p.t, gpa::planner::toString(p.status));
    out << line << reason;
    std::snprintf(line, sizeof line, ",%.3f,%.3f,%.3f,%d,%d,%.3f,%.3f,%d,%d,%d,%d,%.3f,%.3f,%.3f\n",
                  p.esdf_ms, p.intent_ms, p.optimize_ms, p.iterations, p.restarts, p.target_range,
                  p.desired_speed, p.searched_legs, p.moved_waypoints, p.target_moved ? 1 : 0,
                  p.target_passed, p.head_clearance, p.min_clearance, p.cpu_ms);
    out << line;
  }
  return static_cast<bool>(out);
}

// What makes the run what it is (the shards of one run agree on all of it): the scenario, the
// operator, the trials and their seeds, and every setting that changes a trial.
nlohmann::json runJson(const Options& o, const gpa::sim::Scenario& scenario,
                       const gpa::eval::TrialConfig& base) {
  auto optional = [](const auto& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  return {{"scenario", scenario.name},
          {"scenario_file", o.scenario},
          {"operator", gpa::sim::toString(o.kind)},
          {"operator_config",
           nlohmann::json::parse(gpa::eval::operatorConfigJson(base.operator_config))},
          {"visibility", o.visibility},
          {"planner", o.bspline ? "bspline" : "minco"},
          {"trials", o.trials},
          {"seed", o.seed},
          {"desired_speed", optional(o.desired_speed)},
          {"world_seed", optional(o.world_seed)},
          {"time_limit_s", optional(o.time_limit)},
          {"depth_rate_hz", base.depth_rate},
          {"optimizer",
           nlohmann::json::parse(gpa::server::optimizerConfigJson(base.runtime.planner.optimizer))},
          {"shard", nullptr}};
}

void printTitle(const nlohmann::json& run, int count) {
  std::string shard;
  if (run["shard"].is_object())
    shard = ", shard " + std::to_string(run["shard"]["index"].get<int>()) + "/" +
            std::to_string(run["shard"]["count"].get<int>()) + " of " +
            std::to_string(run["trials"].get<int>());
  std::printf(
      "%s, %s operator, %d trial%s%s, J_vis %s%s\n", run["scenario"].get<std::string>().c_str(),
      run["operator"].get<std::string>().c_str(), count, count == 1 ? "" : "s", shard.c_str(),
      run["visibility"].get<bool>() ? "on" : "off",
      run.value("planner", "minco") == "bspline" ? ", EGO-Planner's B-spline optimiser" : "");
  const nlohmann::json& b = run["operator_config"]["budget"];
  std::printf(
      "operator error budget (both kinds): direction %.2f deg wandering (%.2f s) + %.2f deg "
      "jitter, reaction %.2f s, lag %.2f s, lead %.2f s, gives up after %.1f s\n",
      b["direction_bias_deg"].get<double>(), b["direction_bias_s"].get<double>(),
      b["direction_jitter_deg"].get<double>(), b["reaction_s"].get<double>(),
      b["lag_s"].get<double>(), b["lead_s"].get<double>(), b["give_up_s"].get<double>());
}

bool writeJson(const std::string& path, const nlohmann::json& doc) {
  std::ofstream out(path);
  out << doc.dump(2) << "\n";
  if (!out) std::cerr << "gpa-eval: cannot write " << path << "\n";
  return static_cast<bool>(out);
}

// gpa-eval merge SHARD.json... [--json FILE]: the shards of one run (all of them, each once) as
// that run: the trials in their order, the table, the summary.
int merge(int argc, char** argv) {
  std::vector<std::string> files;
  std::string json_out;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json" && i + 1 < argc) {
      json_out = argv[++i];
    } else if (!a.empty() && a[0] == '-') {
      usageError("merge: unknown argument \"" + a + "\"");
    } else {
      files.push_back(a);
    }
  }
  if (files.empty()) usageError("merge: no shard files given");
  nlohmann::json run, trials = nlohmann::json::array();
  std::vector<std::string> shard_of;  // the file each shard index came from
  double sim_total = 0.0, wall_total = 0.0;
  for (const std::string& file : files) {
    nlohmann::json doc;
    try {
      std::ifstream in(file);
      if (!in) throw std::runtime_error("cannot open it");
      doc = nlohmann::json::parse(in);
      if (!doc.contains("run") || !doc["run"]["shard"].is_object())
        throw std::runtime_error("not a shard's --json (no run.shard): made by gpa-eval --shard?");
    } catch (const std::exception& e) {
      std::cerr << "gpa-eval merge: " << file << ": " << e.what() << "\n";
      return 2;
    }
    nlohmann::json this_run = doc["run"];
    const int index = this_run["shard"]["index"].get<int>();
    const int count = this_run["shard"]["count"].get<int>();
    this_run["shard"] = nullptr;
    if (run.is_null()) {
      run = this_run;
      shard_of.assign(static_cast<std::size_t>(count), "");
    } else if (this_run != run || static_cast<int>(shard_of.size()) != count) {
      std::cerr << "gpa-eval merge: " << file << " is a shard of another run than " << files[0]
                << " (scenario, operator, trials, seed, settings or shard count differ)\n";
      return 2;
    }
    if (index < 0 || index >= count || !shard_of[static_cast<std::size_t>(index)].empty()) {
      std::cerr << "gpa-eval merge: " << file << ": shard " << index << "/" << count
                << (index >= 0 && index < count
                        ? " is given twice (also " + shard_of[static_cast<std::size_t>(index)] + ")"
                        : " is out of range")
                << "\n";
      return 2;
    }
    shard_of[static_cast<std::size_t>(index)] = file;
    for (const nlohmann::json& t : doc["trials"]) {
      trials.push_back(t);
      sim_total += t["sim_time_s"].get<double>();
    }
    wall_total += doc.value("wall_time_s", 0.0);
  }
  for (std::size_t k = 0; k < shard_of.size(); ++k) {
    if (shard_of[k].empty()) {
      std::cerr << "gpa-eval merge: shard " << k << "/" << shard_of.size()
                << " is missing: a summary of part of the run would mislead\n";
      return 2;
    }
  }
  std::sort(trials.begin(), trials.end(), [](const nlohmann::json& a, const nlohmann::json& b) {
    return a["index"].get<int>() < b["index"].get<int>();
  });
  for (std::size_t k = 0; k < trials.size(); ++k) {
    if (trials[k]["index"].get<std::size_t>() != k ||
        trials.size() != run["trials"].get<std::size_t>()) {
      std::cerr << "gpa-eval merge: the shards hold " << trials.size() << " trials, not the run's "
                << run["trials"].get<int>() << " (trial " << k << " is not where it should be)\n";
      return 2;
    }
  }
  printTitle(run, static_cast<int>(trials.size()));
  gpa::eval::printTrials(stdout, trials);
  const nlohmann::json summary = gpa::eval::summaryJson(trials);
  gpa::eval::printSummary(stdout, trials, summary);
  std::printf("%.1f s simulated in %.1f s of %zu shards' wall time: %.1fx real time per shard\n",
              sim_total, wall_total, shard_of.size(), sim_total / std::max(wall_total, 1e-9));
  if (!json_out.empty()) {
    const nlohmann::json doc = {{"scenario", run["scenario"]},
                                {"operator", run["operator"]},
                                {"visibility", run["visibility"]},
                                {"run", run},
                                {"trials", trials},
                                {"summary", summary},
                                {"wall_time_s", wall_total},
                                {"realtime_factor", sim_total / std::max(wall_total, 1e-9)},
                                {"shards", shard_of.size()}};
    if (!writeJson(json_out, doc)) return 1;
  }
  return 0;
}

// gpa-eval experiment NAME [options]: a preset of the paper's experiments (experiment.hpp).
int experiment(int argc, char** argv) {
  gpa::eval::ExperimentOptions o;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usageError(a + ": needs a value");
      return argv[++i];
    };
    if (a == "--seeds") {
      o.seeds = static_cast<int>(parseInteger(a, value(), 1, 100000));
    } else if (a == "--seed") {
      o.seed = static_cast<std::uint32_t>(parseInteger(a, value(), 0, 4000000000L));
    } else if (a == "--jobs") {
      o.jobs = static_cast<int>(parseInteger(a, value(), 1, 256));
    } else if (a == "--out") {
      o.out_dir = value();
    } else if (a == "--operator-config") {
      o.operator_config = value();
    } else if (a == "--time-limit") {
      o.time_limit = parseNumber(a, value());
      if (!(*o.time_limit > 0.0)) usageError("--time-limit: must be positive");
    } else if (a == "--quiet") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      usageError("experiment: unknown argument \"" + a + "\"");
    } else if (o.name.empty()) {
      o.name = a;
    } else {
      usageError("experiment: one experiment at a time, got \"" + o.name + "\" and \"" + a + "\"");
    }
  }
  if (o.name.empty())
    usageError("experiment: which one? (speed, racing, maze, visibility, indoor, outdoor)");
  return gpa::eval::runExperiment(o, stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "merge") return merge(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "experiment") return experiment(argc, argv);
  const Options o = parse(argc, argv);
  gpa::eval::TrialConfig base;
  gpa::sim::Scenario scenario;
  try {
    if (!o.config.empty())
      base.runtime.planner.optimizer = gpa::server::loadOptimizerConfig(o.config);
    if (!o.operator_config.empty())
      base.operator_config = gpa::eval::loadOperatorConfig(o.operator_config);
    scenario = gpa::sim::loadScenario(o.scenario, o.world_seed);
  } catch (const std::exception& e) {
    std::cerr << "gpa-eval: " << e.what() << "\n";
    return 2;
  }
  base.operator_kind = o.kind;
  base.runtime.planner.bspline = o.bspline;
  base.desired_speed = o.desired_speed;
  base.visibility = o.visibility;
  base.time_limit_s = o.time_limit;
  if (o.depth_rate) base.depth_rate = *o.depth_rate;
  if (const std::string e = gpa::eval::validate(base); !e.empty()) {
    std::cerr << "gpa-eval: " << e << "\n";
    return 2;
  }
  if (o.desired_speed && *o.desired_speed > base.runtime.planner.intent.throttle.max_speed) {
    std::cerr << "gpa-eval: --desired-speed " << *o.desired_speed
              << " m/s is above the throttle's maximum of "
              << base.runtime.planner.intent.throttle.max_speed << " m/s\n";
    return 2;
  }

  // The folders, made (or found) before the trials, so a bad path costs nothing.
  for (const auto& [flag, dir] : {std::pair<const char*, std::string>{"--trace-dir", o.trace_dir},
                                  {"--record", o.record_dir},
                                  {"--snapshots", o.snapshot_dir}}) {
    if (dir.empty()) continue;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir)) {
      std::cerr << "gpa-eval: " << flag << " " << dir << " is not a directory that can be made"
                << (ec ? ": " + ec.message() : std::string()) << "\n";
      return 2;
    }
  }

  // This run's trials: all of them, or every N-th from K (--shard K/N).
  std::vector<int> indices;
  for (int k = o.shard; k < o.trials; k += o.shards) indices.push_back(k);
  if (indices.empty()) {
    std::cerr << "gpa-eval: --shard " << o.shard << "/" << o.shards << " has no trials of "
              << o.trials << "\n";
    return 2;
  }
  const int count = static_cast<int>(indices.size());
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<gpa::eval::TrialJob> jobs_list;
  for (const int k : indices) {
    gpa::eval::TrialJob job{base, k};
    job.config.seed = o.seed + static_cast<std::uint32_t>(k);
    if (!o.record_dir.empty())
      job.config.record_file = std::filesystem::path(o.record_dir) /
                               ("trial-" + std::to_string(job.config.seed) + ".mcap");
    if (!o.snapshot_dir.empty()) {
      job.config.snapshot_every = o.snapshot_every.value_or(20);
      job.config.snapshot_dir = o.snapshot_dir;
      job.config.snapshot_prefix = scenario.name + "-" + std::to_string(job.config.seed);
    }
    jobs_list.push_back(std::move(job));
  }
  const gpa::eval::PoolResult pool = gpa::eval::runTrials(
      scenario, std::move(jobs_list), o.jobs,
      [&o](const gpa::eval::TrialJob& job, const gpa::eval::TrialResult& r) {
        if (!o.quiet)
          std::fprintf(stderr, "gpa-eval: trial %d (seed %u) done: %.1f s simulated in %.1f s\n",
                       job.index, job.config.seed, r.sim_time_s, r.wall_time_s);
      });
  const std::vector<gpa::eval::TrialResult>& results = pool.results;
  const int jobs = pool.jobs;
  const double wall = pool.wall_s;
  for (int n = 0; n < count; ++n) {
    if (!pool.errors[static_cast<std::size_t>(n)].empty()) {
      std::cerr << "gpa-eval: trial " << indices[static_cast<std::size_t>(n)] << ": "
                << pool.errors[static_cast<std::size_t>(n)] << "\n";
      return 1;
    }
  }

  nlohmann::json trials = nlohmann::json::array();
  double sim_total = 0.0;
  for (int n = 0; n < count; ++n) {
    trials.push_back(gpa::eval::trialJson(results[static_cast<std::size_t>(n)],
                                          indices[static_cast<std::size_t>(n)]));
    sim_total += results[static_cast<std::size_t>(n)].sim_time_s;
  }
  nlohmann::json run = runJson(o, scenario, base);
  if (o.shards > 1) run["shard"] = {{"index", o.shard}, {"count", o.shards}};
  printTitle(run, count);
  gpa::eval::printTrials(stdout, trials);
  const nlohmann::json summary = gpa::eval::summaryJson(trials);
  gpa::eval::printSummary(stdout, trials, summary);
  const double realtime_factor = sim_total / wall;
  std::printf("%.1f s simulated in %.1f s, %d trial%s at a time on %d core%s: %.1fx real time\n",
              sim_total, wall, jobs, jobs == 1 ? "" : "s", cores, cores == 1 ? "" : "s",
              realtime_factor);

  if (!o.trace_dir.empty()) {
    for (const gpa::eval::TrialResult& r : results) {
      const std::string path = o.trace_dir + "/trial-" + std::to_string(r.seed) + ".csv";
      const std::string replans = o.trace_dir + "/replans-" + std::to_string(r.seed) + ".csv";
      if (!writeTrace(path, r, scenario.world, base.runtime.planner.optimizer.drone_radius) ||
          !writeReplans(replans, r)) {
        std::cerr << "gpa-eval: cannot write " << path << " or " << replans << "\n";
        return 1;
      }
    }
  }
  if (!o.json.empty()) {
    const nlohmann::json doc = {{"scenario", scenario.name},
                                {"operator", gpa::sim::toString(o.kind)},
                                {"visibility", o.visibility},
                                {"run", run},
                                {"trials", trials},
                                {"summary", summary},
                                {"wall_time_s", wall},
                                {"realtime_factor", realtime_factor},
                                {"jobs", jobs}};
    if (!writeJson(o.json, doc)) return 1;
  }
  return 0;
}
