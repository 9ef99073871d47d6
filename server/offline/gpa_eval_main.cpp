// gpa-eval: headless trials of a scenario with a simulated operator, as fast as the CPU allows
// (server/README.md, gpa-eval). Trials are spread over the cores (one thread each, --jobs; the last
// ones borrow the idle cores for rendering and the ESDF); each is deterministic for its
// seed (seed + trial index), so the table and the JSON are the same on every run but for the wall
// times.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/offline/eval/trial.hpp"
#include "server/offline/plan/plan_io.hpp"

namespace {

constexpr const char* kUsage =
    "usage: gpa-eval --scenario NAME|FILE [--operator gaze|rc] [--trials N] [--seed S]\n"
    "                [--desired-speed V] [--no-visibility] [--json FILE] [--jobs J]\n"
    "                [--config FILE] [--world-seed W] [--time-limit S] [--depth-rate HZ]\n"
    "                [--trace-dir DIR] [--record DIR] [--quiet]\n"
    "Flies N trials of the scenario (a name from assets/scenarios or a .json file) with a "
    "simulated\n"
    "operator through the whole onboard pipeline, headless and faster than real time, and prints "
    "the\n"
    "ground-truth metrics per trial and averaged. Trial k uses seed S + k (the operator, the "
    "depth\n"
    "noise); --world-seed reseeds the scenario's generators (forest). --config: a planner config\n"
    "(assets/config/planner.json's format). --no-visibility turns J_vis off. --depth-rate: the\n"
    "simulated depth camera's frame rate (default 10 Hz). --jobs: trials run\n"
    "side by side (default: the number of cores). --trace-dir: one CSV per trial "
    "(trial-<seed>.csv) of\n"
    "the 100 Hz trace: time, position, velocity, speed, desired speed, flying, yaw, true "
    "clearance;\n"
    "and replans-<seed>.csv, one line per replan: time, status, reason, milliseconds, iterations,\n"
    "the local target's range, the desired speed and the warm-start legs replaced by A*.\n"
    "--record: one MCAP file per trial (trial-<seed>.mcap): what the runtime consumed and\n"
    "commanded, every replan's statistics, the trial's metadata and the scenario file.\n";

struct Options {
  std::string scenario;
  gpa::sim::OperatorKind kind = gpa::sim::OperatorKind::kGaze;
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
    } else if (a == "--trials") {
      o.trials = static_cast<int>(parseInteger(a, value(), 1, 10000));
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
    } else if (a == "--quiet") {
      o.quiet = true;
    } else {
      usageError("unknown argument \"" + a + "\"");
    }
  }
  if (o.scenario.empty()) usageError("--scenario is required");
  return o;
}

nlohmann::json optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::optional<double> mean(const std::vector<std::optional<double>>& values) {
  double sum = 0.0;
  int n = 0;
  for (const auto& v : values) {
    if (v) {
      sum += *v;
      ++n;
    }
  }
  return n > 0 ? std::optional<double>(sum / n) : std::nullopt;
}

std::string cell(const std::optional<double>& v, const char* format) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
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
         "speed,searched_legs,"
         "target_moved,target_passed,head_clearance,min_clearance\n";
  char line[192];
  for (const gpa::runtime::ReplanRecord& p : r.stats.history) {
    std::string reason = p.reason;
    std::replace(reason.begin(), reason.end(), ',', ';');
    std::replace(reason.begin(), reason.end(), '\n', ' ');
    std::snprintf(line, sizeof line, "%.2f,%s,", p.t, gpa::planner::toString(p.status));
    out << line << reason;
    std::snprintf(line, sizeof line, ",%.3f,%.3f,%.3f,%d,%d,%.3f,%.3f,%d,%d,%d,%.3f,%.3f\n",
                  p.esdf_ms, p.intent_ms, p.optimize_ms, p.iterations, p.restarts, p.target_range,
                  p.desired_speed, p.searched_legs, p.target_moved ? 1 : 0, p.target_passed,
                  p.head_clearance, p.min_clearance);
    out << line;
  }
  return static_cast<bool>(out);
}

nlohmann::json trialJson(const gpa::eval::TrialResult& r) {
  const gpa::eval::TrialMetrics& m = r.metrics;
  nlohmann::json first_seen = nlohmann::json::array();
  for (const auto& d : m.first_seen_m) first_seen.push_back(optional(d));
  return {
      {"seed", r.seed},
      {"success_rate", optional(m.success_rate)},
      {"finish_time_s", optional(m.finish_time_s)},
      {"topological_stability", optional(m.topological_stability)},
      {"collisions", m.collisions},
      {"min_clearance_m", optional(m.min_clearance_m)},
      {"mean_speed", optional(m.mean_speed)},
      {"speed_std", optional(m.speed_std)},
      {"max_speed", m.max_speed},
      {"first_seen_m", first_seen},
      // Beyond the metrics: what a reader needs to interpret them.
      {"finished", r.finished},
      {"passed", m.passed},
      {"elements", m.total},
      {"topology_switches", m.switches},
      {"min_clearance_at", m.min_clearance_id},
      {"desired_speed", r.desired_speed},
      {"mean_desired_speed", optional(m.mean_desired_speed)},
      {"first_seen_ids", m.first_seen_ids},
      {"sim_time_s", r.sim_time_s},
      {"wall_time_s", r.wall_time_s},
      {"replans", r.stats.replans},
      {"planned", r.stats.planned},
      {"brakes", r.stats.brakes},
      {"hovers", r.stats.hovers},
      {"failed_replans", r.stats.failures},
      {"escapes", r.stats.escapes},
      {"flown_on_after_failure", r.stats.flown_on},
      {"mean_replan_ms", r.mean_replan_ms},
      {"max_replan_ms", r.max_replan_ms},
      {"blinks", r.blinks},
      {"glances", r.glances},
  };
}

}  // namespace

int main(int argc, char** argv) {
  const Options o = parse(argc, argv);
  gpa::eval::TrialConfig base;
  gpa::sim::Scenario scenario;
  try {
    if (!o.config.empty())
      base.runtime.planner.optimizer = gpa::server::loadOptimizerConfig(o.config);
    scenario = gpa::sim::loadScenario(o.scenario, o.world_seed);
  } catch (const std::exception& e) {
    std::cerr << "gpa-eval: " << e.what() << "\n";
    return 2;
  }
  base.operator_kind = o.kind;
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
                                  {"--record", o.record_dir}}) {
    if (dir.empty()) continue;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir)) {
      std::cerr << "gpa-eval: " << flag << " " << dir << " is not a directory that can be made"
                << (ec ? ": " + ec.message() : std::string()) << "\n";
      return 2;
    }
  }

  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int jobs = std::clamp(o.jobs > 0 ? o.jobs : cores, 1, o.trials);
  std::vector<gpa::eval::TrialResult> results(static_cast<std::size_t>(o.trials));
  std::vector<std::string> errors(static_cast<std::size_t>(o.trials));
  std::atomic<int> next{0};
  std::mutex print;
  // The cores are shared out among the trials in flight: when the last trials run alone, they
  // render and refresh their ESDF on the cores the finished ones left (the results are the same).
  std::atomic<int> running{0};
  base.threads = [&running, cores] { return std::max(1, cores / std::max(1, running.load())); };
  const auto wall0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (int k = next++; k < o.trials; k = next++) {
      gpa::eval::TrialConfig c = base;
      c.seed = o.seed + static_cast<std::uint32_t>(k);
      if (!o.record_dir.empty())
        c.record_file =
            std::filesystem::path(o.record_dir) / ("trial-" + std::to_string(c.seed) + ".mcap");
      ++running;
      try {
        results[static_cast<std::size_t>(k)] = gpa::eval::runTrial(scenario, c);
      } catch (const std::exception& e) {
        errors[static_cast<std::size_t>(k)] = e.what();
      }
      --running;
      if (!o.quiet) {
        std::lock_guard lock(print);
        const gpa::eval::TrialResult& r = results[static_cast<std::size_t>(k)];
        std::fprintf(stderr, "gpa-eval: trial %d (seed %u) done: %.1f s simulated in %.1f s\n", k,
                     c.seed, r.sim_time_s, r.wall_time_s);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  for (int k = 0; k < o.trials; ++k) {
    if (!errors[static_cast<std::size_t>(k)].empty()) {
      std::cerr << "gpa-eval: trial " << k << ": " << errors[static_cast<std::size_t>(k)] << "\n";
      return 1;
    }
  }

  // The table.
  double sim_total = 0.0;
  std::printf("%s, %s operator, %d trial%s, J_vis %s\n", scenario.name.c_str(),
              gpa::sim::toString(o.kind), o.trials, o.trials == 1 ? "" : "s",
              o.visibility ? "on" : "off");
  std::printf("%6s %8s %9s %6s %5s %9s %11s %9s %9s %s\n", "seed", "success", "finish_s", "T_s",
              "coll", "clear_m", "speed", "max_v", "end", "first_seen_m");
  for (const gpa::eval::TrialResult& r : results) {
    const gpa::eval::TrialMetrics& m = r.metrics;
    sim_total += r.sim_time_s;
    std::string seen;
    for (const auto& d : m.first_seen_m) {
      if (!seen.empty()) seen += ' ';
      seen += cell(d, "%.2f");
    }
    const std::string speed = cell(m.mean_speed, "%.2f") + "+-" + cell(m.speed_std, "%.2f");
    const std::string success = std::to_string(m.passed) + "/" + std::to_string(m.total);
    std::printf("%6u %8s %9s %6s %5d %9s %11s %9.2f %9s %s\n", r.seed, success.c_str(),
                cell(m.finish_time_s, "%.1f").c_str(),
                m.topological_stability ? cell(m.topological_stability, "%.2f").c_str()
                                        : (m.total > 0 ? "inf" : "-"),
                m.collisions, cell(m.min_clearance_m, "%.3f").c_str(), speed.c_str(), m.max_speed,
                r.finished ? "finished" : "timeout", seen.empty() ? "-" : seen.c_str());
  }

  // The summary: each key averaged over the trials that have it; T_s pooled over every element of
  // every trial (sum N_sum / sum N_switch, the paper's ratio over the whole experiment).
  auto collect = [&](auto get) {
    std::vector<std::optional<double>> v;
    for (const gpa::eval::TrialResult& r : results) v.push_back(get(r.metrics));
    return mean(v);
  };
  int elements = 0, switches = 0, collisions = 0, finished = 0;
  for (const gpa::eval::TrialResult& r : results) {
    elements += r.metrics.total;
    switches += r.metrics.switches;
    collisions += r.metrics.collisions;
    finished += r.finished ? 1 : 0;
  }
  const std::optional<double> pooled_ts =
      switches > 0 ? std::optional<double>(static_cast<double>(elements) / switches) : std::nullopt;
  std::size_t surprises = results.front().metrics.first_seen_m.size();
  nlohmann::json first_seen = nlohmann::json::array();
  for (std::size_t i = 0; i < surprises; ++i) {
    first_seen.push_back(
        optional(collect([&](const gpa::eval::TrialMetrics& m) { return m.first_seen_m[i]; })));
  }
  nlohmann::json summary = {
      {"success_rate",
       optional(collect([](const gpa::eval::TrialMetrics& m) { return m.success_rate; }))},
      {"finish_time_s",
       optional(collect([](const gpa::eval::TrialMetrics& m) { return m.finish_time_s; }))},
      {"topological_stability", optional(pooled_ts)},
      {"collisions", static_cast<double>(collisions) / o.trials},
      {"min_clearance_m",
       optional(collect([](const gpa::eval::TrialMetrics& m) { return m.min_clearance_m; }))},
      {"mean_speed",
       optional(collect([](const gpa::eval::TrialMetrics& m) { return m.mean_speed; }))},
      {"speed_std",
       optional(collect([](const gpa::eval::TrialMetrics& m) { return m.speed_std; }))},
      {"max_speed", *collect([](const gpa::eval::TrialMetrics& m) {
         return std::optional<double>(m.max_speed);
       })},
      {"first_seen_m", first_seen},
      {"finished", static_cast<double>(finished) / o.trials},
      {"topology_switches", switches},
  };
  const double realtime_factor = sim_total / wall;
  const std::optional<double> success = collect([](const auto& m) { return m.success_rate; });
  const std::string success_text = success ? cell(*success * 100.0, "%.0f%%") : std::string("-");
  const std::string ts_text =
      pooled_ts ? cell(pooled_ts, "%.2f") : std::string(elements > 0 ? "inf" : "-");
  std::printf(
      "summary: success %s, finish %s s, T_s %s, collisions %d, min clearance %s m, speed %s+-%s "
      "m/s (desired %.2f), "
      "max %.2f m/s, %d/%d finished\n",
      success_text.c_str(),
      cell(collect([](const auto& m) { return m.finish_time_s; }), "%.1f").c_str(), ts_text.c_str(),
      collisions, cell(collect([](const auto& m) { return m.min_clearance_m; }), "%.3f").c_str(),
      cell(collect([](const auto& m) { return m.mean_speed; }), "%.2f").c_str(),
      cell(collect([](const auto& m) { return m.speed_std; }), "%.2f").c_str(),
      results.front().desired_speed, summary["max_speed"].get<double>(), finished, o.trials);
  std::printf("%.1f s simulated in %.1f s, %d trial%s at a time on %d core%s: %.1fx real time\n",
              sim_total, wall, jobs, jobs == 1 ? "" : "s", cores, cores == 1 ? "" : "s",
              realtime_factor);

  if (!o.trace_dir.empty()) {
    for (const gpa::eval::TrialResult& r : results) {
      std::string path = o.trace_dir;
      path += "/trial-";
      path += std::to_string(r.seed);
      path += ".csv";
      std::string replans = o.trace_dir;
      replans += "/replans-";
      replans += std::to_string(r.seed);
      replans += ".csv";
      if (!writeTrace(path, r, scenario.world, base.runtime.planner.optimizer.drone_radius) ||
          !writeReplans(replans, r)) {
        std::cerr << "gpa-eval: cannot write " << path << " or " << replans << "\n";
        return 1;
      }
    }
  }
  if (!o.json.empty()) {
    nlohmann::json trials = nlohmann::json::array();
    for (const gpa::eval::TrialResult& r : results) trials.push_back(trialJson(r));
    const nlohmann::json doc = {{"scenario", scenario.name},
                                {"operator", gpa::sim::toString(o.kind)},
                                {"visibility", o.visibility},
                                {"trials", trials},
                                {"summary", summary},
                                {"realtime_factor", realtime_factor},
                                {"jobs", jobs}};
    std::ofstream out(o.json);
    out << doc.dump(2) << "\n";
    if (!out) {
      std::cerr << "gpa-eval: cannot write " << o.json << "\n";
      return 1;
    }
  }
  return 0;
}
