// gpa-bench-check: reads gpa-bench JSON reports (--benchmark_format=json, every repetition kept)
// and checks the budgets of tests/README.md (Benchmark budgets) for the benchmarks they hold.
//
// What gates (exit status) holds on a busy machine: each figure is compared with one measured in
// the same run, the same repetitions interleaved at random
// (--benchmark_enable_random_interleaving), each benchmark's fastest repetition taken (load only
// ever adds time), in CPU time (a busy machine's other processes take the CPU away from a
// benchmark; CPU time does not count that wait, real time does). Either a natural peer (the dense
// MINCO solve, DynamicEDT3D, naive marching, World::raycast against ViewRays), or, where there is
// none, BM_MachineSpeed: a fixed kernel whose time on the reference machine (a quiet 2-core machine
// of the project's kind) is kReferenceMachineSpeedMs; an absolute budget is scaled by how much
// slower the kernel ran here. The absolute budgets are printed beside them and gate only with
// --strict.
//
// Prints one row per check and a closing "budgets: N passed, N failed" line (gating checks only);
// exits 1 on any gating failure, 2 on an unreadable report or one that holds no budgeted group.
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

// BM_MachineSpeed's fastest repetition on the reference machine (CPU time, ms). In six readings
// over three quiet runs there it read 0.84-0.99 ms (a run's draw of physical pages moves its
// memory gathers).
constexpr double kReferenceMachineSpeedMs = 0.91;
// A machine-scaled budget compares two minima that each move between runs by that much (the
// kernel by up to 8 % either way of its reference): the gate allows the ratio 15 % of noise, so
// it fails on a regression, not on a draw.
constexpr double kRatioNoise = 1.15;

struct Figure {
  double real_ns = -1.0;    // fastest repetition's real time per iteration
  double cpu_ns = -1.0;     // fastest repetition's CPU time per iteration
  double per_piece_s = -1;  // the MINCO benchmarks' counter, fastest repetition
  double max_abs_err_m = -1;
  std::map<std::string, double> counters;  // the replan benchmark's, fastest repetition each
  std::string error;                       // a repetition's error_message (skipped)
  int repetitions = 0;
};

double toNs(double t, const std::string& unit) {
  if (unit == "ns") return t;
  if (unit == "us") return t * 1e3;
  if (unit == "ms") return t * 1e6;
  return t * 1e9;
}

// "BM_X/40/real_time", "BM_X/process_time/real_time" and "BM_X/40/iterations:10/manual_time"
// name the benchmark "BM_X/40"; thread counts stay ("BM_X/threads:2").
std::string benchmarkName(std::string name) {
  for (const char* tag : {"/real_time", "/process_time", "/manual_time"}) {
    for (std::size_t at; (at = name.find(tag)) != std::string::npos;)
      name.erase(at, std::strlen(tag));
  }
  if (const std::size_t at = name.find("/iterations:"); at != std::string::npos)
    name.erase(at, name.find('/', at + 1) - at);  // (to the end when it is the last part)
  return name;
}

void read(const nlohmann::json& report, std::map<std::string, Figure>& figures) {
  for (const auto& b : report.at("benchmarks")) {
    if (b.value("run_type", "iteration") != "iteration")
      continue;  // aggregates are recomputed here
    Figure& f = figures[benchmarkName(b.value("run_name", b.at("name").get<std::string>()))];
    const std::string unit = b.value("time_unit", "ns");
    const double real = toNs(b.at("real_time").get<double>(), unit);
    const double cpu = toNs(b.at("cpu_time").get<double>(), unit);
    auto fastest = [](double& slot, double v) { slot = slot < 0 ? v : std::min(slot, v); };
    fastest(f.real_ns, real);
    fastest(f.cpu_ns, cpu);
    if (b.contains("per_piece")) fastest(f.per_piece_s, b.at("per_piece").get<double>());
    if (b.contains("max_abs_err_m"))
      f.max_abs_err_m = std::max(f.max_abs_err_m, b.at("max_abs_err_m").get<double>());
    if (b.value("error_occurred", false))
      f.error = b.value("error_message", std::string("an error"));
    for (const char* stage : {"all", "esdf", "intent", "optimize", "cpu"})
      for (const char* q : {"_p50", "_p99"}) {
        const std::string key = std::string(stage) + q;
        if (!b.contains(key)) continue;
        auto it = f.counters.find(key);
        const double v = b.at(key).get<double>();
        f.counters[key] = it == f.counters.end() ? v : std::min(it->second, v);
      }
    for (const char* key : {"snapshots", "failed_pct"})
      if (b.contains(key)) f.counters[key] = b.at(key).get<double>();
    ++f.repetitions;
  }
}

class Checker {
 public:
  Checker(const std::map<std::string, Figure>& figures, bool strict)
      : figures_(figures), strict_(strict) {}

  bool holds(const std::string& prefix) const {
    return std::any_of(figures_.begin(), figures_.end(),
                       [&](const auto& kv) { return kv.first.rfind(prefix, 0) == 0; });
  }
  // The figure, or nullptr after a failed row naming what is missing.
  const Figure* need(const std::string& name) {
    auto it = figures_.find(name);
    if (it != figures_.end()) return &it->second;
    row(true, false, name + " is missing from the report");
    return nullptr;
  }
  // A same-run comparison: always gates.
  void gate(bool ok, const std::string& what) { row(true, ok, what); }
  // An absolute budget: gates only in strict mode.
  void absolute(bool ok, const std::string& what) {
    row(strict_, ok, what + (strict_ ? "" : "  [gates with --strict]"));
  }

  // A figure printed for the record: no verdict.
  void info(const std::string& what) { std::printf("%-5s %-6s %s\n", "info", "", what.c_str()); }

  // How much slower than on the reference machine the kernel ran in this run.
  double machineFactor() {
    const std::string name = "BM_MachineSpeed";
    const Figure* k = need(name);
    if (!k) return -1.0;
    const double nominal_ns = kReferenceMachineSpeedMs * 1e6;
    std::printf(
        "%-5s %-6s %s: %.3f ms of CPU, %.2fx the reference machine's %.3f ms; machine factor %.2f "
        "(%.0f %% allowed for noise)\n",
        "info", "", name.c_str(), k->cpu_ns * 1e-6, k->cpu_ns / nominal_ns, nominal_ns * 1e-6,
        k->cpu_ns / nominal_ns * kRatioNoise, (kRatioNoise - 1.0) * 100.0);
    return k->cpu_ns / nominal_ns * kRatioNoise;
  }

  int passed() const { return passed_; }
  int failed() const { return failed_; }

 private:
  void row(bool gating, bool ok, const std::string& what) {
    const char* verdict = ok ? "PASS" : (gating ? "FAIL" : "over");
    std::printf("%-5s %-6s %s\n", gating ? "gate" : "abs", verdict, what.c_str());
    if (gating) (ok ? passed_ : failed_)++;
  }
  const std::map<std::string, Figure>& figures_;
  bool strict_;
  int passed_ = 0, failed_ = 0;
};

std::string format(const char* fmt, auto... args) {
  char line[320];
  std::snprintf(line, sizeof line, fmt, args...);
  return line;
}

void checkMinco(Checker& c) {
  for (int M : {5, 10, 20, 40, 80}) {
    const Figure* f = c.need("BM_MincoEvalGrad/" + std::to_string(M));
    if (f)
      c.absolute(
          f->per_piece_s <= 0.5e-6,
          format("BM_MincoEvalGrad/%d: %.3f us per piece (budget 0.5)", M, f->per_piece_s * 1e6));
  }
  const Figure* p10 = c.need("BM_MincoEvalGrad/10");
  const Figure* p80 = c.need("BM_MincoEvalGrad/80");
  if (p10 && p80) {
    const double r = (p80->cpu_ns / 80.0) / (p10->cpu_ns / 10.0);
    c.gate(r <= 1.5,
           format("linear in M: per piece at M=80 is %.2fx that at M=10 (budget <= 1.5x)", r));
  }
  for (int M : {20, 40}) {
    const Figure* band = c.need("BM_MincoEvalGrad/" + std::to_string(M));
    const Figure* dense = c.need("BM_MincoDenseReference/" + std::to_string(M));
    const double budget = 10.0;
    if (band && dense) {
      const double r = dense->cpu_ns / band->cpu_ns;
      c.gate(r >= budget,
             format("dense solve at M=%d is %.1fx slower than the band solve (budget >= %.0fx)", M,
                    r, budget));
    }
  }
}

void checkEsdf(Checker& c) {
  const Figure* ours = c.need("BM_EsdfRefresh");
  const Figure* peer = c.need("BM_DynamicEdt3dReference");
  if (ours)
    c.absolute(ours->real_ns <= 10e6,
               format("BM_EsdfRefresh: %.2f ms per refresh of the window (budget 10)",
                      ours->real_ns * 1e-6));
  if (ours && peer) {
    const double r = peer->cpu_ns / ours->cpu_ns;
    c.gate(r >= 3.0, format("DynamicEDT3D on the same grid is %.1fx slower (budget >= 3x)", r));
  }
  if (ours)
    c.gate(ours->max_abs_err_m >= 0 && ours->max_abs_err_m <= 1e-4,
           format("BM_EsdfRefresh: max_abs_err_m %.3g against brute force (budget 1e-4)",
                  ours->max_abs_err_m));
}

void checkFusion(Checker& c) {
  const Figure* ours = c.need("BM_DepthFusion");
  const Figure* naive = c.need("BM_DepthFusionNaive");
  if (ours)
    c.absolute(
        ours->real_ns <= 3e6,
        format("BM_DepthFusion: %.2f ms per 640 x 480 frame (budget 3)", ours->real_ns * 1e-6));
  if (ours && naive) {
    const double r = naive->cpu_ns / ours->cpu_ns;
    c.gate(r >= 5.0, format("naive per-ray marching is %.1fx slower (budget >= 5x)", r));
  }
}

void checkTopology(Checker& c) {
  static const char* kScenes[] = {"gap", "beside", "on a pillar", "ring before a wall", "forest"};
  const double factor = c.machineFactor();
  for (int scene = 0; scene < 5; ++scene) {
    const Figure* f = c.need("BM_TopologicalPath/" + std::to_string(scene));
    if (!f) continue;
    const double ms = f->real_ns * 1e-6, cpu_ms = f->cpu_ns * 1e-6;
    c.absolute(ms <= 4.0, format("BM_TopologicalPath/%d (%s): %.3f ms on 640 x 480 (budget 4)",
                                 scene, kScenes[scene], ms));
    if (factor > 0)
      c.gate(cpu_ms <= 4.0 * factor,
             format("BM_TopologicalPath/%d (%s): %.3f ms of CPU, budget 4 ms x machine factor %.2f",
                    scene, kScenes[scene], cpu_ms, factor));
  }
}

void checkRender(Checker& c) {
  const Figure* naive = c.need("BM_RayCast/0");
  const Figure* view = c.need("BM_RayCast/1");
  const Figure* pair1 = c.need("BM_RenderFrames/1");
  const Figure* pair2 = c.need("BM_RenderFrames/2");
  if (naive && view) {
    const double r = naive->cpu_ns / view->cpu_ns;
    c.gate(r >= 2.5, format("one frame's primary rays through World::raycast are %.1fx slower than "
                            "through ViewRays (budget >= 2.5x)",
                            r));
  }
  if (naive && pair1) {
    const double r = pair1->cpu_ns / naive->cpu_ns;
    c.gate(r <= 1.3, format("a depth + FPV frame pair on one thread costs %.2fx one frame's "
                            "primary rays through World::raycast (budget <= 1.3x)",
                            r));
  }
  if (pair2)
    c.absolute(
        pair2->real_ns <= 28e6,
        format("BM_RenderFrames/2: %.2f ms per depth + FPV frame pair on two threads (budget 28)",
               pair2->real_ns * 1e-6));
}

void checkStream(Checker& c) {
  const Figure* f = c.need("BM_FpvStream/8");
  const double factor = c.machineFactor();
  if (!f) return;
  const double ms = f->cpu_ns * 1e-6;
  c.absolute(ms <= 33.3, format("BM_FpvStream/8: %.2f ms of CPU per 640 x 480 JPEG frame to 8 "
                                "viewers (budget 33.3: one core at 30 fps)",
                                ms));
  if (factor > 0)
    c.gate(
        ms <= 33.3 * factor,
        format("BM_FpvStream/8: %.2f ms of CPU, budget 33.3 ms x machine factor %.2f", ms, factor));
}

void checkRecord(Checker& c) {
  const Figure* f = c.need("BM_RecordFlightSecond/1");  // zstd, gpa-server's default
  const double factor = c.machineFactor();
  if (!f) return;
  const double ms = f->cpu_ns * 1e-6;
  c.absolute(ms <= 50.0, format("BM_RecordFlightSecond/1: %.2f ms of CPU per second of a live "
                                "flight recorded, zstd (budget 50: 5 %% of a core)",
                                ms));
  if (factor > 0)
    c.gate(ms <= 50.0 * factor,
           format("BM_RecordFlightSecond/1: %.2f ms of CPU, budget 50 ms x machine factor %.2f", ms,
                  factor));
}

// The replan benchmark (BM_ReplanRecorded, the planner's own clocks over recorded replans): that
// every scenario's snapshots were replanned gates; the stage times are the planner's wall clocks
// (load inflates them, and no peer does the same job), so their budgets, one replan's all stages
// at p50 <= 1.5 ms and p99 <= 5 ms, are absolute.
void checkReplan(Checker& c) {
  for (const char* scenario : {"forest", "racing"}) {
    const std::string name = std::string("BM_ReplanRecorded/") + scenario;
    const Figure* f = c.need(name);
    if (!f) continue;
    const auto& k = f->counters;
    const bool ran = f->error.empty() && k.count("snapshots") && k.at("snapshots") >= 1 &&
                     k.count("all_p50") && k.count("all_p99");
    c.gate(ran, ran ? format("%s: %.0f snapshots replanned", name.c_str(), k.at("snapshots"))
                    : name + ": not replanned" + (f->error.empty() ? "" : ": " + f->error));
    if (!ran) continue;
    c.absolute(k.at("all_p50") <= 1.5,
               format("%s: one replan, all stages, p50 %.2f ms (budget 1.5)", name.c_str(),
                      k.at("all_p50")));
    c.absolute(k.at("all_p99") <= 5.0, format("%s: one replan, all stages, p99 %.2f ms (budget 5)",
                                              name.c_str(), k.at("all_p99")));
    std::string stages;
    for (const char* stage : {"esdf", "intent", "optimize"}) {
      const std::string p50 = std::string(stage) + "_p50", p99 = std::string(stage) + "_p99";
      if (k.count(p50) && k.count(p99))
        stages += format(" %s %.2f / %.2f;", stage, k.at(p50), k.at(p99));
    }
    if (k.count("cpu_p50") && k.count("cpu_p99"))
      stages += format(" all stages' CPU time %.2f / %.2f;", k.at("cpu_p50"), k.at("cpu_p99"));
    c.info(format("%s: p50 / p99 ms:%s failed %.1f %%", name.c_str(), stages.c_str(),
                  k.count("failed_pct") ? k.at("failed_pct") : -1.0));
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool strict = false;
  std::vector<std::string> paths;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--strict") == 0) {
      strict = true;
    } else if (std::strcmp(argv[i], "--print-reference") == 0) {  // the kernel's reference times
      std::printf("BM_MachineSpeed %.6f\n", kReferenceMachineSpeedMs);
      return 0;
    } else {
      paths.emplace_back(argv[i]);
    }
  }
  if (paths.empty()) {
    std::cerr
        << "usage: gpa-bench-check [--strict] REPORT.json... | gpa-bench-check --print-reference\n";
    return 2;
  }
  std::map<std::string, Figure> figures;
  for (const std::string& path : paths) {
    std::ifstream in(path);
    if (!in) {
      std::cerr << "gpa-bench-check: " << path << ": cannot open report\n";
      return 2;
    }
    try {
      // Google Benchmark writes NaN for an aggregate it cannot compute (the coefficient of
      // variation of a counter that is 0 in every repetition), which JSON has no word for.
      std::stringstream text;
      text << in.rdbuf();
      read(nlohmann::json::parse(std::regex_replace(
               text.str(), std::regex(R"(:\s*-?(NaN|nan|inf|Inf)\b)"), ": null")),
           figures);
    } catch (const std::exception& e) {
      std::cerr << "gpa-bench-check: " << path << ": " << e.what() << "\n";
      return 2;
    }
  }
  Checker c(figures, strict);
  bool any = false;
  const std::pair<const char*, void (*)(Checker&)> groups[] = {
      {"BM_Minco", checkMinco},
      {"BM_EsdfRefresh", checkEsdf},
      {"BM_DepthFusion", checkFusion},
      {"BM_TopologicalPath", checkTopology},
      {"BM_RenderFrames", checkRender},
      {"BM_FpvStream", checkStream},
      {"BM_RecordFlightSecond", checkRecord},
      {"BM_ReplanRecorded", checkReplan}};
  for (const auto& [prefix, check] : groups) {
    if (!c.holds(prefix)) continue;
    any = true;
    check(c);
  }
  if (!any) {
    std::cerr << "gpa-bench-check: the reports hold no MINCO, ESDF, depth fusion, topological "
                 "path, render, stream, record or replan benchmarks\n";
    return 2;
  }
  std::printf("budgets%s: %d passed, %d failed\n", strict ? " (strict)" : "", c.passed(),
              c.failed());
  return c.failed() == 0 ? 0 : 1;
}
