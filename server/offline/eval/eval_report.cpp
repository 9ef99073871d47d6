#include "server/offline/eval/eval_report.hpp"

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

namespace gpa::eval {
namespace {

using nlohmann::json;

json optional(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
std::optional<double> number(const json& v) {
  return v.is_number() ? std::optional<double>(v.get<double>()) : std::nullopt;
}

// The mean of the values present (in the trials' order: the same sum for the same trials).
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

std::optional<double> meanOf(const json& trials, const char* key) {
  std::vector<std::optional<double>> v;
  for (const json& t : trials) v.push_back(number(t.at(key)));
  return mean(v);
}

std::string cell(const std::optional<double>& v, const char* format) {
  if (!v) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, *v);
  return buf;
}

}  // namespace

json trialJson(const TrialResult& r, int index) {
  const TrialMetrics& m = r.metrics;
  json first_seen = json::array();
  for (const auto& d : m.first_seen_m) first_seen.push_back(optional(d));
  return {
      {"index", index},
      {"seed", r.seed},
      {"success_rate", optional(m.success_rate)},
      {"finish_time_s", optional(m.finish_time_s)},
      {"topological_stability", optional(m.topological_stability)},
      {"collisions", m.collisions},
      {"min_clearance_m", optional(m.min_clearance_m)},
      {"mean_speed", optional(m.mean_speed)},
      {"speed_std", optional(m.speed_std)},
      {"speed_error_rms", optional(m.speed_error_rms)},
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
      {"leads", r.leads},
      {"given_up", r.given_up},
  };
}

json summaryJson(const json& trials) {
  int elements = 0, switches = 0, collisions = 0, finished = 0;
  for (const json& t : trials) {
    elements += t.at("elements").get<int>();
    switches += t.at("topology_switches").get<int>();
    collisions += t.at("collisions").get<int>();
    finished += t.at("finished").get<bool>() ? 1 : 0;
  }
  const double n = static_cast<double>(trials.size());
  const std::optional<double> pooled_ts =
      switches > 0 ? std::optional<double>(static_cast<double>(elements) / switches) : std::nullopt;
  const std::size_t surprises = trials.empty() ? 0 : trials.front().at("first_seen_m").size();
  json first_seen = json::array();
  for (std::size_t i = 0; i < surprises; ++i) {
    std::vector<std::optional<double>> v;
    for (const json& t : trials) v.push_back(number(t.at("first_seen_m").at(i)));
    first_seen.push_back(optional(mean(v)));
  }
  return {
      {"success_rate", optional(meanOf(trials, "success_rate"))},
      {"finish_time_s", optional(meanOf(trials, "finish_time_s"))},
      {"topological_stability", optional(pooled_ts)},
      {"collisions", collisions / n},
      {"min_clearance_m", optional(meanOf(trials, "min_clearance_m"))},
      {"mean_speed", optional(meanOf(trials, "mean_speed"))},
      {"speed_std", optional(meanOf(trials, "speed_std"))},
      {"speed_error_rms", optional(meanOf(trials, "speed_error_rms"))},
      {"max_speed", optional(meanOf(trials, "max_speed"))},
      {"first_seen_m", first_seen},
      {"finished", finished / n},
      {"topology_switches", switches},
  };
}

void printTrials(std::FILE* out, const json& trials) {
  std::fprintf(out, "%6s %8s %9s %6s %5s %9s %11s %9s %9s %s\n", "seed", "success", "finish_s",
               "T_s", "coll", "clear_m", "speed", "max_v", "end", "first_seen_m");
  for (const json& t : trials) {
    std::string seen;
    for (const json& d : t.at("first_seen_m")) {
      if (!seen.empty()) seen += ' ';
      seen += cell(number(d), "%.2f");
    }
    const std::string speed =
        cell(number(t.at("mean_speed")), "%.2f") + "+-" + cell(number(t.at("speed_std")), "%.2f");
    const int total = t.at("elements").get<int>();
    const std::string success =
        std::to_string(t.at("passed").get<int>()) + "/" + std::to_string(total);
    const std::optional<double> ts = number(t.at("topological_stability"));
    std::fprintf(
        out, "%6u %8s %9s %6s %5d %9s %11s %9.2f %9s %s\n", t.at("seed").get<unsigned>(),
        success.c_str(), cell(number(t.at("finish_time_s")), "%.1f").c_str(),
        ts ? cell(ts, "%.2f").c_str() : (total > 0 ? "inf" : "-"), t.at("collisions").get<int>(),
        cell(number(t.at("min_clearance_m")), "%.3f").c_str(), speed.c_str(),
        t.at("max_speed").get<double>(), t.at("finished").get<bool>() ? "finished" : "timeout",
        seen.empty() ? "-" : seen.c_str());
  }
}

void printSummary(std::FILE* out, const json& trials, const json& summary) {
  int elements = 0, finished = 0, collisions = 0;
  for (const json& t : trials) {
    elements += t.at("elements").get<int>();
    finished += t.at("finished").get<bool>() ? 1 : 0;
    collisions += t.at("collisions").get<int>();
  }
  const std::optional<double> success = number(summary.at("success_rate"));
  const std::optional<double> ts = number(summary.at("topological_stability"));
  const std::string success_text = success ? cell(*success * 100.0, "%.0f%%") : std::string("-");
  const std::string ts_text = ts ? cell(ts, "%.2f") : std::string(elements > 0 ? "inf" : "-");
  std::fprintf(out,
               "summary: success %s, finish %s s, T_s %s, collisions %d, min clearance %s m, "
               "speed %s+-%s m/s (desired %.2f), max %.2f m/s, %d/%zu finished\n",
               success_text.c_str(), cell(number(summary.at("finish_time_s")), "%.1f").c_str(),
               ts_text.c_str(), collisions,
               cell(number(summary.at("min_clearance_m")), "%.3f").c_str(),
               cell(number(summary.at("mean_speed")), "%.2f").c_str(),
               cell(number(summary.at("speed_std")), "%.2f").c_str(),
               trials.empty() ? 0.0 : trials.front().at("desired_speed").get<double>(),
               number(summary.at("max_speed")).value_or(0.0), finished, trials.size());
}

}  // namespace gpa::eval
