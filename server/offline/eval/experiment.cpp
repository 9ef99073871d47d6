#include "server/offline/eval/experiment.hpp"

#include <algorithm>
#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "server/offline/eval/eval_report.hpp"
#include "server/offline/eval/operator_config_io.hpp"
#include "server/offline/eval/svg_plot.hpp"
#include "server/offline/eval/trial_pool.hpp"

namespace gpa::eval {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Arm {
  std::string label;
  sim::OperatorKind kind = sim::OperatorKind::kGaze;
  bool visibility = true;
  traj::VisibilityForm form = traj::VisibilityForm::kRatio;
  bool bspline = false;  // EGO-Planner's B-spline optimiser instead of ours
};

// One metric of a trial; none where the trial has nothing to measure.
using Value = std::function<std::optional<double>(const TrialResult&)>;

struct Metric {
  std::string label, unit;
  Value value;
  std::optional<double> paper_value;  // the paper's number, where it gives one
  std::string paper;                  // what the paper reports, in words
  bool pooled_ts = false;             // T_s pooled over the trials (a bootstrap interval)
  double scale = 1.0;                 // printed and plotted times this (S in %)
  bool proportion = false;            // a rate in [0, 1]: its interval is cut to that range
};

struct Preset {
  std::string name, scenario, title;
  std::vector<Arm> arms;
  std::vector<Metric> metrics;
  bool paired = false;         // the arms share the operator and the seeds: differences by seed
  bool speed_profile = false;  // plot the speed over time
  std::string note;            // what the paper's figure shows, how the arms are made fair
};

// The time (s) from the first move (0.1 m/s) to 11 m from the start, and the top speed (m/s)
// until then: the paper's indoor figures, over the first 11 m of the course.
std::optional<std::pair<double, double>> first11m(const TrialResult& r) {
  const std::vector<TraceSample>& s = r.trace.samples;
  if (s.empty()) return std::nullopt;
  const Eigen::Vector3d start = s.front().position;
  std::optional<double> t0;
  double top = 0.0;
  for (const TraceSample& x : s) {
    const double speed = x.velocity.norm();
    if (!t0 && speed > 0.1) t0 = x.t;
    top = std::max(top, speed);
    if ((x.position - start).norm() >= 11.0) {
      if (!t0) return std::nullopt;
      return std::pair{x.t - *t0, top};
    }
  }
  return std::nullopt;
}

Value firstSeen(int k) {
  return [k](const TrialResult& r) -> std::optional<double> {
    const auto& f = r.metrics.first_seen_m;
    return static_cast<std::size_t>(k) < f.size() ? f[static_cast<std::size_t>(k)] : std::nullopt;
  };
}

std::optional<double> meanFirstSeen(const TrialResult& r) {
  double sum = 0;
  for (const auto& f : r.metrics.first_seen_m) {
    if (!f) return std::nullopt;  // one not seen at all: the mean means nothing
    sum += *f;
  }
  if (r.metrics.first_seen_m.empty()) return std::nullopt;
  return sum / static_cast<double>(r.metrics.first_seen_m.size());
}

std::vector<Metric> firstSeenMetrics(const std::string& paper) {
  std::vector<Metric> m;
  for (int k = 0; k < 3; ++k)
    m.push_back({"first seen SO" + std::to_string(k + 1), "m", firstSeen(k), {}, paper});
  m.push_back({"first seen, mean of SO1-3", "m", meanFirstSeen, {}, paper});
  return m;
}

std::vector<Preset> presets() {
  const Value success = [](const TrialResult& r) { return r.metrics.success_rate; };
  const Value finish = [](const TrialResult& r) { return r.metrics.finish_time_s; };
  const Value max_speed = [](const TrialResult& r) -> std::optional<double> {
    return r.metrics.max_speed;
  };
  const Value mean_speed = [](const TrialResult& r) { return r.metrics.mean_speed; };
  const Value speed_std = [](const TrialResult& r) { return r.metrics.speed_std; };
  const Value speed_error = [](const TrialResult& r) { return r.metrics.speed_error_rms; };
  std::vector<Preset> p;
  p.push_back({"speed",
               "forest",
               "keeping the desired speed: ours against EGO-Planner's B-spline (paper Sec. VI-B)",
               {{"MINCO (ours), J_vis off", sim::OperatorKind::kGaze, false},
                {"EGO-Planner B-spline", sim::OperatorKind::kGaze, false,
                 traj::VisibilityForm::kRatio, true}},
               {{"mean speed", "m/s", mean_speed, 1.5, "ours nearer 1.5 m/s (Fig. 7)"},
                {"speed error (RMS)", "m/s", speed_error, {}, "ours smaller (Fig. 7)"},
                {"speed std", "m/s", speed_std, {}, "ours steadier (Fig. 7)"},
                {"max speed", "m/s", max_speed, {}, "not given"},
                {"T (finish)", "s", finish, {}, "not given"}},
               true,
               true,
               "Both arms: the forest, the gaze operator asking for 1.5 m/s, the same map, intent "
               "and warm start; J_vis off in ours, as in the paper; EGO-Planner's knots spaced for "
               "the desired speed, its per-axis limit 1.2 x it."});
  p.push_back({"racing",
               "racing",
               "drone racing: gaze against the RC method (paper Sec. VI-C)",
               {{"gaze (ours)", sim::OperatorKind::kGaze}, {"RC method", sim::OperatorKind::kRc}},
               {{"S",
                 "%",
                 success,
                 {},
                 "gaze above RC (Fig. 9, no numbers in the text)",
                 false,
                 100.0,
                 true},
                {"T_s", "", {}, {}, "gaze above RC (Fig. 9)", true},
                {"T (finish)", "s", finish, {}, "gaze below RC (Fig. 9)"}},
               false,
               true,
               "Both arms: the same course, seeds, error budget, map, optimiser and local-target "
               "rules; only the intent differs (gaze and Algorithm 1, or the sticks)."});
  p.push_back(
      {"maze",
       "maze",
       "perception awareness: PA against NoPA, the surprise obstacles (paper Sec. VI-D)",
       {{"PA (ours)", sim::OperatorKind::kGaze, true}, {"NoPA", sim::OperatorKind::kGaze, false}},
       firstSeenMetrics("PA farther than NoPA for each SO (Fig. 12, no numbers)"),
       true,
       false,
       "Both arms: the gaze operator with the leading gaze, the same seeds; NoPA is J_vis "
       "off (its weight 0), all else equal."});
  p.push_back(
      {"visibility",
       "maze",
       "the visibility penalty: this paper's (Eq. 16) against IROS'21's (Eq. 19) in the maze",
       {{"Eq. 16 (ours)", sim::OperatorKind::kGaze, true, traj::VisibilityForm::kRatio},
        {"IROS'21 Eq. 19", sim::OperatorKind::kGaze, true, traj::VisibilityForm::kIros2021}},
       firstSeenMetrics("Eq. 16 clears occlusion better (Sec. V-C, Fig. 5: one hand-built case)"),
       true,
       false,
       "Both arms: the same weight and balls (N = 20, rho = 0.8); the paper scaled the two "
       "costs to the same order, which the shared weight does only roughly."});
  std::vector<Metric> indoor = {{"time over the first 11 m", "s",
                                 [](const TrialResult& r) -> std::optional<double> {
                                   const auto f = first11m(r);
                                   return f ? std::optional<double>(f->first) : std::nullopt;
                                 },
                                 7.5, "7.5 s (Table I)"},
                                {"top speed over the first 11 m", "m/s",
                                 [](const TrialResult& r) -> std::optional<double> {
                                   const auto f = first11m(r);
                                   return f ? std::optional<double>(f->second) : std::nullopt;
                                 },
                                 1.97, "1.97 m/s (Table I)"},
                                {"S, whole course",
                                 "%",
                                 success,
                                 {},
                                 "all gates and rings passed (Sec. VI-E)",
                                 false,
                                 100.0,
                                 true},
                                {"T (finish)", "s", finish, {}, "not given"}};
  p.push_back({"indoor",
               "indoor",
               "indoor system test: 11 m of pillars, then gates and rings (paper Sec. VI-E)",
               {{"gaze (ours)", sim::OperatorKind::kGaze}},
               indoor,
               false,
               true,
               "The paper's volunteers flew as fast as they could; the simulated operator asks "
               "for the scenario's desired speed."});
  p.push_back({"outdoor",
               "outdoor",
               "outdoor system test: 35 x 35 m of gates and rings (paper Sec. VI-E)",
               {{"gaze (ours)", sim::OperatorKind::kGaze}},
               {{"T (finish)", "s", finish, 49.5, "49.5 s (Sec. VI-E)"},
                {"max speed", "m/s", max_speed, 1.96, "1.96 m/s (Sec. VI-E)"},
                {"S", "%", success, {}, "all passed", false, 100.0, true}},
               false,
               true,
               "The course is ours, built to the paper's description (35 x 35 m, gates and rings "
               "in order), not the paper's own."});
  return p;
}

double tQuantile(double df) { return boost::math::quantile(boost::math::students_t(df), 0.975); }

// Welch's interval for the difference of two independent means.
Interval welch(const std::vector<double>& a, const std::vector<double>& b) {
  Interval out;
  if (a.size() < 2 || b.size() < 2) return out;
  const Interval ia = meanInterval(a), ib = meanInterval(b);
  auto variance = [](const std::vector<double>& v, double mean) {
    double s = 0;
    for (const double x : v) s += (x - mean) * (x - mean);
    return s / static_cast<double>(v.size() - 1);
  };
  const double va = variance(a, ia.mean) / a.size(), vb = variance(b, ib.mean) / b.size();
  out.mean = ia.mean - ib.mean;
  out.n = static_cast<int>(std::min(a.size(), b.size()));
  if (va + vb == 0.0) {
    out.low = out.high = out.mean;
    return out;
  }
  const double df = (va + vb) * (va + vb) / (va * va / (a.size() - 1) + vb * vb / (b.size() - 1));
  const double h = tQuantile(df) * std::sqrt(va + vb);
  out.low = out.mean - h;
  out.high = out.mean + h;
  return out;
}

// T_s pooled over the trials (sum N_sum / sum N_switch) with a percentile bootstrap over the
// trials (2000 resamples, a fixed seed: the same interval every run).
Interval pooledTs(const std::vector<const TrialResult*>& trials) {
  Interval out;
  out.n = static_cast<int>(trials.size());
  auto ratio = [](double total, double switches) { return switches > 0 ? total / switches : kInf; };
  double total = 0, switches = 0;
  for (const TrialResult* t : trials) {
    total += t->metrics.total;
    switches += t->metrics.switches;
  }
  out.mean = ratio(total, switches);
  if (trials.size() < 2) return out;
  std::mt19937_64 rng(2022);
  std::uniform_int_distribution<std::size_t> pick(0, trials.size() - 1);
  std::vector<double> boot;
  for (int b = 0; b < 2000; ++b) {
    double bt = 0, bs = 0;
    for (std::size_t k = 0; k < trials.size(); ++k) {
      const TrialResult* t = trials[pick(rng)];
      bt += t->metrics.total;
      bs += t->metrics.switches;
    }
    boot.push_back(ratio(bt, bs));
  }
  std::sort(boot.begin(), boot.end());
  out.low = boot[static_cast<std::size_t>(0.025 * (boot.size() - 1))];
  out.high = boot[static_cast<std::size_t>(0.975 * (boot.size() - 1))];
  return out;
}

std::string shown(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string shown(const Interval& i, double scale) {
  if (i.n == 0) return "-";
  std::string s = shown(i.mean * scale);
  if (i.low && i.high) s += " [" + shown(*i.low * scale) + ", " + shown(*i.high * scale) + "]";
  return s;
}

json intervalJson(const Interval& i, double scale) {
  auto value = [&](std::optional<double> v) {
    return v && std::isfinite(*v) ? json(*v * scale) : json(nullptr);
  };
  return {{"mean", value(i.n > 0 ? std::optional<double>(i.mean) : std::nullopt)},
          {"low", value(i.low)},
          {"high", value(i.high)},
          {"n", i.n}};
}

bool writeFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) std::cerr << "gpa-eval experiment: cannot write " << path.string() << "\n";
  return static_cast<bool>(out);
}

std::string slug(const std::string& label) {
  std::string s;
  for (const char c : label) {
    if (std::isalnum(static_cast<unsigned char>(c)))
      s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    else if (!s.empty() && s.back() != '-')
      s += '-';
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  return s;
}

}  // namespace

Interval meanInterval(const std::vector<double>& values) {
  Interval out;
  out.n = static_cast<int>(values.size());
  if (values.empty()) return out;
  double sum = 0;
  for (const double v : values) sum += v;
  out.mean = sum / static_cast<double>(values.size());
  if (values.size() < 2) return out;
  double sq = 0;
  for (const double v : values) sq += (v - out.mean) * (v - out.mean);
  const double se =
      std::sqrt(sq / static_cast<double>(values.size() - 1) / static_cast<double>(values.size()));
  const double h = tQuantile(static_cast<double>(values.size() - 1)) * se;
  out.low = out.mean - h;
  out.high = out.mean + h;
  return out;
}

std::vector<std::string> experimentNames() {
  std::vector<std::string> names;
  for (const Preset& p : presets()) names.push_back(p.name);
  return names;
}

int runExperiment(const ExperimentOptions& o, std::FILE* out) {
  const std::vector<Preset> all = presets();
  const auto preset =
      std::find_if(all.begin(), all.end(), [&](const Preset& p) { return p.name == o.name; });
  if (preset == all.end()) {
    std::string names;
    for (const Preset& p : all) names += (names.empty() ? "" : ", ") + p.name;
    std::cerr << "gpa-eval experiment: unknown experiment \"" << o.name
              << "\" (available: " << names << ")\n";
    return 2;
  }
  const Preset& p = *preset;
  TrialConfig base;
  sim::Scenario scenario;
  try {
    if (!o.operator_config.empty()) base.operator_config = loadOperatorConfig(o.operator_config);
    scenario = sim::loadScenario(p.scenario);
  } catch (const std::exception& e) {
    std::cerr << "gpa-eval experiment: " << e.what() << "\n";
    return 2;
  }
  base.time_limit_s = o.time_limit;
  const std::filesystem::path dir = o.out_dir.empty() ? "experiment-" + p.name : o.out_dir;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    std::cerr << "gpa-eval experiment: --out " << dir.string()
              << " is not a folder that can be made\n";
    return 2;
  }

  // Every arm's trials in one pool: trial k of each arm has seed + k.
  std::vector<TrialJob> jobs;
  for (std::size_t a = 0; a < p.arms.size(); ++a) {
    for (int k = 0; k < o.seeds; ++k) {
      TrialJob job{base, static_cast<int>(a * o.seeds + k)};
      job.config.seed = o.seed + static_cast<std::uint32_t>(k);
      job.config.operator_kind = p.arms[a].kind;
      job.config.visibility = p.arms[a].visibility;
      job.config.runtime.planner.optimizer.visibility.form = p.arms[a].form;
      job.config.runtime.planner.bspline = p.arms[a].bspline;
      jobs.push_back(std::move(job));
    }
  }
  const PoolResult pool =
      runTrials(scenario, jobs, o.jobs, [&](const TrialJob& job, const TrialResult& r) {
        if (!o.quiet)
          std::fprintf(stderr, "gpa-eval experiment %s: %s, seed %u: %.1f s simulated in %.1f s\n",
                       p.name.c_str(),
                       p.arms[static_cast<std::size_t>(job.index / o.seeds)].label.c_str(),
                       job.config.seed, r.sim_time_s, r.wall_time_s);
      });
  for (std::size_t n = 0; n < pool.errors.size(); ++n) {
    if (!pool.errors[n].empty()) {
      std::cerr << "gpa-eval experiment: trial " << n << ": " << pool.errors[n] << "\n";
      return 1;
    }
  }
  auto armTrials = [&](std::size_t a) {
    std::vector<const TrialResult*> v;
    for (int k = 0; k < o.seeds; ++k) v.push_back(&pool.results[a * o.seeds + k]);
    return v;
  };

  const json budget = json::parse(operatorConfigJson(base.operator_config))["budget"];
  std::fprintf(out, "%s\n%d seeds from %u per arm, scenario %s\n", p.title.c_str(), o.seeds, o.seed,
               scenario.name.c_str());
  std::fprintf(out,
               "operator error budget (every arm): direction %.2f deg wandering (%.2f s) + %.2f "
               "deg jitter, reaction %.2f s, lag %.2f s, lead %.2f s, gives up after %.1f s\n",
               budget["direction_bias_deg"].get<double>(), budget["direction_bias_s"].get<double>(),
               budget["direction_jitter_deg"].get<double>(), budget["reaction_s"].get<double>(),
               budget["lag_s"].get<double>(), budget["lead_s"].get<double>(),
               budget["give_up_s"].get<double>());
  std::fprintf(out, "%s\n", p.note.c_str());
  std::fprintf(out, "means with 95 %% confidence intervals [low, high]%s\n\n",
               p.arms.size() > 1
                   ? (p.paired ? "; difference: first arm minus second, paired by seed"
                               : "; difference: first arm minus second (Welch)")
                   : "");
  std::fprintf(out, "%-36s", "metric");
  for (const Arm& a : p.arms) std::fprintf(out, " %-26s", a.label.c_str());
  if (p.arms.size() == 2) std::fprintf(out, " %-26s", "difference");
  std::fprintf(out, " paper\n");

  json metrics = json::array();
  for (const Metric& m : p.metrics) {
    const std::string label = m.unit.empty() ? m.label : m.label + " (" + m.unit + ")";
    std::fprintf(out, "%-36s", label.c_str());
    json arms = json::array();
    std::vector<ArmSeries> series;
    std::vector<std::vector<std::optional<double>>> per_seed;
    for (std::size_t a = 0; a < p.arms.size(); ++a) {
      const std::vector<const TrialResult*> trials = armTrials(a);
      Interval i;
      std::vector<double> values;
      std::vector<std::optional<double>> seeded;
      if (m.pooled_ts) {
        i = pooledTs(trials);
      } else {
        for (const TrialResult* t : trials) {
          const std::optional<double> v = m.value(*t);
          seeded.push_back(v);
          if (v) values.push_back(*v);
        }
        i = meanInterval(values);
        if (m.proportion && i.low && i.high) {
          i.low = std::max(*i.low, 0.0);
          i.high = std::min(*i.high, 1.0);
        }
      }
      per_seed.push_back(seeded);
      std::fprintf(out, " %-26s", shown(i, m.scale).c_str());
      std::vector<double> scaled;
      for (const double v : values) scaled.push_back(v * m.scale);
      json entry = intervalJson(i, m.scale);
      entry["arm"] = p.arms[a].label;
      entry["values"] = scaled;
      arms.push_back(entry);
      ArmSeries s{p.arms[a].label, scaled, {}, {}, {}};
      if (i.n > 0) s.mean = i.mean * m.scale;
      if (i.low) s.low = *i.low * m.scale;
      if (i.high) s.high = *i.high * m.scale;
      series.push_back(s);
    }
    json entry = {{"metric", m.label}, {"unit", m.unit}, {"arms", arms}, {"paper", m.paper}};
    if (m.paper_value) entry["paper_value"] = *m.paper_value;
    if (p.arms.size() == 2) {
      Interval d;
      if (!m.pooled_ts && p.paired) {
        std::vector<double> diffs;
        for (std::size_t k = 0; k < per_seed[0].size(); ++k) {
          if (per_seed[0][k] && per_seed[1][k]) diffs.push_back(*per_seed[0][k] - *per_seed[1][k]);
        }
        d = meanInterval(diffs);
      } else if (!m.pooled_ts) {
        std::vector<double> a, b;
        for (const auto& v : per_seed[0])
          if (v) a.push_back(*v);
        for (const auto& v : per_seed[1])
          if (v) b.push_back(*v);
        d = welch(a, b);
      }
      std::fprintf(out, " %-26s", m.pooled_ts ? "-" : shown(d, m.scale).c_str());
      if (!m.pooled_ts) entry["difference"] = intervalJson(d, m.scale);
    }
    std::fprintf(out, " %s\n", m.paper.c_str());
    metrics.push_back(entry);
    const std::string file = p.name + "-" + slug(m.label) + ".svg";
    if (!writeFile(dir / file, boxPlotSvg(p.title.substr(0, p.title.find(':')) + ": " + m.label,
                                          m.unit, series, m.paper_value)))
      return 1;
  }

  json arms = json::array();
  std::vector<Line> lines;
  for (std::size_t a = 0; a < p.arms.size(); ++a) {
    json trials = json::array();
    for (int k = 0; k < o.seeds; ++k) {
      const TrialResult& r = pool.results[a * o.seeds + k];
      trials.push_back(trialJson(r, k));
      if (p.speed_profile) {
        Line l{p.arms[a].label, static_cast<int>(a), {}, {}};
        for (std::size_t i = 0; i < r.trace.samples.size(); i += 10) {  // 10 Hz
          l.x.push_back(r.trace.samples[i].t);
          l.y.push_back(r.trace.samples[i].velocity.norm());
        }
        lines.push_back(std::move(l));
      }
    }
    arms.push_back(
        {{"label", p.arms[a].label},
         {"operator", sim::toString(p.arms[a].kind)},
         {"visibility", p.arms[a].visibility},
         {"visibility_form", p.arms[a].form == traj::VisibilityForm::kRatio ? "ratio" : "iros2021"},
         {"planner", p.arms[a].bspline ? "bspline" : "minco"},
         {"trials", trials}});
  }
  if (p.speed_profile &&
      !writeFile(dir / (p.name + "-speed.svg"),
                 linePlotSvg(p.title.substr(0, p.title.find(':')) + ": speed, every trial",
                             "time (s)", "speed (m/s)", lines)))
    return 1;
  const json data = {{"experiment", p.name},
                     {"title", p.title},
                     {"scenario", scenario.name},
                     {"seeds", o.seeds},
                     {"seed", o.seed},
                     {"time_limit_s", o.time_limit ? json(*o.time_limit) : json(nullptr)},
                     {"operator_config", json::parse(operatorConfigJson(base.operator_config))},
                     {"note", p.note},
                     {"metrics", metrics},
                     {"arms", arms},
                     {"wall_time_s", pool.wall_s}};
  if (!writeFile(dir / "data.json", data.dump(1) + "\n")) return 1;
  std::fprintf(out, "\n%zu trials in %.1f s; data and plots in %s\n", pool.results.size(),
               pool.wall_s, dir.string().c_str());
  return 0;
}

}  // namespace gpa::eval
