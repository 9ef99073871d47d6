// gpa-bench-check: reads one gpa-bench JSON report (--benchmark_format=json, with or without
// repetitions; medians are used when present) and checks the budgets of DESIGN.md for the
// benchmarks it holds (any of the groups below):
//   MINCO, when any BM_Minco* is in the report:
//   - coefficients + energy + full gradient at most 0.5 us per piece for every M;
//   - linear in M: time per piece at M = 80 within 1.5x of that at M = 10;
//   - the dense solve of the same system at least 10x slower at M = 40.
//   ESDF, when BM_EsdfRefresh or BM_DynamicEdt3dReference is in the report:
//   - the refresh of the 100 x 100 x 40 window at most 10 ms (real time);
//   - DynamicEDT3D on the same grid at least 3x slower;
//   - max_abs_err_m (every voxel against brute force) at most 1e-4 m.
//   Depth fusion, when BM_DepthFusion is in the report:
//   - one 640 x 480 frame into the default window at most 3 ms (real time);
//   - the naive per-ray marching peer (BM_DepthFusionNaive) at least 5x slower.
//   Algorithm 1, when BM_TopologicalPath is in the report:
//   - every 640 x 480 scene (BM_TopologicalPath/0 to /4) at most 1 ms (real time).
//   Rendering, when BM_RenderFrames is in the report:
//   - one 640 x 480 depth frame and one FPV frame of the forest on two threads
//     (BM_RenderFrames/2) at most 28 ms (real time): inside a 30 Hz frame (33 ms) with margin
//     for this shared machine's drift (measured 21-23 ms on a quiet machine).
//   The FPV stream, when BM_FpvStream is in the report:
//   - one 640 x 480 frame JPEG-encoded, wrapped and sent to 8 viewers (BM_FpvStream/8) at most
//     33.3 ms of process CPU time (all threads): one core at 30 fps.
// Prints each check and a closing "N passed, N failed" line; exits non-zero on any failure,
// and when the report holds none of the groups.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

namespace {

struct Figures {
  std::map<std::string, double> per_piece_s;    // benchmark name -> seconds per piece
  std::map<std::string, double> real_ns;        // benchmark name -> real time per iteration, ns
  std::map<std::string, double> cpu_ns;         // benchmark name -> CPU time per iteration, ns
  std::map<std::string, double> max_abs_err_m;  // benchmark name -> that user counter
};

double toNs(double t, const std::string& unit) {
  if (unit == "ns") return t;
  if (unit == "us") return t * 1e3;
  if (unit == "ms") return t * 1e6;
  return t * 1e9;
}

Figures read(const nlohmann::json& report) {
  Figures f;
  bool has_median = false;
  for (const auto& b : report.at("benchmarks")) {
    has_median = has_median || b.value("aggregate_name", "") == "median";
  }
  for (const auto& b : report.at("benchmarks")) {
    const std::string aggregate = b.value("aggregate_name", "");
    if (has_median ? aggregate != "median" : !aggregate.empty()) continue;
    std::string name = b.value("run_name", b.at("name").get<std::string>());
    // UseRealTime() and MeasureProcessCPUTime() benchmarks carry them in their names.
    for (const std::string suffix : {"/real_time", "/process_time"}) {
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        name.resize(name.size() - suffix.size());
      }
    }
    if (b.contains("per_piece")) f.per_piece_s[name] = b.at("per_piece").get<double>();
    if (b.contains("max_abs_err_m")) f.max_abs_err_m[name] = b.at("max_abs_err_m").get<double>();
    f.real_ns[name] = toNs(b.at("real_time").get<double>(), b.value("time_unit", "ns"));
    f.cpu_ns[name] = toNs(b.at("cpu_time").get<double>(), b.value("time_unit", "ns"));
  }
  return f;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: gpa-bench-check REPORT.json\n";
    return 2;
  }
  std::ifstream in(argv[1]);
  if (!in) {
    std::cerr << "gpa-bench-check: " << argv[1] << ": cannot open report\n";
    return 2;
  }
  Figures f;
  try {
    f = read(nlohmann::json::parse(in));
  } catch (const std::exception& e) {
    std::cerr << "gpa-bench-check: " << argv[1] << ": " << e.what() << "\n";
    return 2;
  }
  int passed = 0, failed = 0;
  auto check = [&](bool ok, const std::string& what) {
    std::printf("%s  %s\n", ok ? "PASS" : "FAIL", what.c_str());
    (ok ? passed : failed)++;
  };
  auto need = [&](const std::map<std::string, double>& m, const std::string& name) -> double {
    auto it = m.find(name);
    if (it == m.end()) {
      check(false, name + " is missing from the report");
      return -1.0;
    }
    return it->second;
  };
  char line[256];
  // a group is checked when any of its benchmarks ran; then each missing one fails
  auto holds = [&](const std::string& prefix) {
    return std::any_of(f.real_ns.begin(), f.real_ns.end(),
                       [&](const auto& kv) { return kv.first.rfind(prefix, 0) == 0; });
  };
  const bool minco = holds("BM_Minco");
  const bool esdf = holds("BM_Esdf") || holds("BM_DynamicEdt3d");
  const bool fusion = holds("BM_DepthFusion");
  const bool topology = holds("BM_TopologicalPath");
  const bool render = holds("BM_RenderFrames");
  const bool stream = holds("BM_FpvStream");
  if (!minco && !esdf && !fusion && !topology && !render && !stream) {
    check(false, "the report holds no MINCO, ESDF, depth fusion, topological path or render benchmarks");
  }
  if (minco) {
    for (int M : {5, 10, 20, 40, 80}) {
      const double s = need(f.per_piece_s, "BM_MincoEvalGrad/" + std::to_string(M));
      if (s < 0) continue;
      std::snprintf(line, sizeof line, "BM_MincoEvalGrad/%d: %.3f us per piece (budget 0.5)", M,
                    s * 1e6);
      check(s <= 0.5e-6, line);
    }
    const double p10 = need(f.per_piece_s, "BM_MincoEvalGrad/10");
    const double p80 = need(f.per_piece_s, "BM_MincoEvalGrad/80");
    if (p10 > 0 && p80 > 0) {
      std::snprintf(line, sizeof line,
                    "linear in M: per piece at M=80 is %.2fx that at M=10 (budget 1.5x)",
                    p80 / p10);
      check(p80 <= 1.5 * p10, line);
    }
    const double band40 = need(f.real_ns, "BM_MincoEvalGrad/40");
    const double dense40 = need(f.real_ns, "BM_MincoDenseReference/40");
    if (band40 > 0 && dense40 > 0) {
      std::snprintf(line, sizeof line,
                    "dense reference at M=40 is %.1fx slower than the band solve (budget >= 10x)",
                    dense40 / band40);
      check(dense40 >= 10.0 * band40, line);
    }
  }
  if (esdf) {
    const double refresh = need(f.real_ns, "BM_EsdfRefresh");
    if (refresh > 0) {
      std::snprintf(line, sizeof line,
                    "BM_EsdfRefresh: %.2f ms per refresh of the window (budget 10)",
                    refresh * 1e-6);
      check(refresh <= 10e6, line);
    }
    const double peer = need(f.real_ns, "BM_DynamicEdt3dReference");
    if (refresh > 0 && peer > 0) {
      std::snprintf(line, sizeof line,
                    "DynamicEDT3D on the same grid is %.1fx slower (budget >= 3x)", peer / refresh);
      check(peer >= 3.0 * refresh, line);
    }
    const double err = need(f.max_abs_err_m, "BM_EsdfRefresh");
    if (err >= 0) {
      std::snprintf(line, sizeof line,
                    "BM_EsdfRefresh: max_abs_err_m %.3g against brute force (budget 1e-4)", err);
      check(err <= 1e-4, line);
    }
  }
  if (fusion) {
    const double frame = need(f.real_ns, "BM_DepthFusion");
    if (frame > 0) {
      std::snprintf(line, sizeof line, "BM_DepthFusion: %.2f ms per 640 x 480 frame (budget 3)", frame * 1e-6);
      check(frame <= 3e6, line);
    }
    const double naive = need(f.real_ns, "BM_DepthFusionNaive");
    if (frame > 0 && naive > 0) {
      std::snprintf(line, sizeof line, "naive per-ray marching is %.1fx slower (budget >= 5x)", naive / frame);
      check(naive >= 5.0 * frame, line);
    }
  }
  if (topology) {
    static const char* kScenes[] = {"gap", "beside", "on a pillar", "ring before a wall", "forest"};
    for (int scene = 0; scene < 5; ++scene) {
      const double t = need(f.real_ns, "BM_TopologicalPath/" + std::to_string(scene));
      if (t < 0) continue;
      std::snprintf(line, sizeof line, "BM_TopologicalPath/%d (%s): %.3f ms on 640 x 480 (budget 1)", scene,
                    kScenes[scene], t * 1e-6);
      check(t <= 1e6, line);
    }
  }
  if (render) {
    const double t = need(f.real_ns, "BM_RenderFrames/2");
    if (t > 0) {
      std::snprintf(line, sizeof line, "BM_RenderFrames/2: %.2f ms per depth + FPV frame pair on two threads (budget 28)",
                    t * 1e-6);
      check(t <= 28e6, line);
    }
  }
  if (stream) {
    const double t = need(f.cpu_ns, "BM_FpvStream/8");
    if (t > 0) {
      std::snprintf(line, sizeof line, "BM_FpvStream/8: %.2f ms of CPU per 640 x 480 JPEG frame to 8 viewers (budget 33.3)", t * 1e-6);
      check(t <= 33.3e6, line);
    }
  }
  std::printf("budgets: %d passed, %d failed\n", passed, failed);
  return failed == 0 ? 0 : 1;
}
