#include "server/onboard/training/training.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "hardware/json/field_reader.hpp"

namespace gpa::training {
namespace {

using json = nlohmann::ordered_json;  // the file's fields in a readable order

constexpr int kMaxRuns = 20;
// The values a result row's string fields may take.
const std::vector<std::string_view> kIntents = {"gaze", "rc"};
const std::vector<std::string_view> kPhases = {"practice", "trial"};
const std::vector<std::string_view> kEnds = {"finished", "time limit", "aborted"};
constexpr const char* kFileName = "training-results.jsonl";

json optionalJson(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

std::string numberText(double v) { return json(v).dump(); }  // shortest round trip, as in the JSON
std::string optionalText(const std::optional<double>& v) {
  return v ? numberText(*v) : std::string();
}

json runJson(const std::optional<RunRef>& r) {
  if (!r) return nullptr;
  return json{{"phase", r->phase}, {"index", r->index}};
}

std::optional<double> mean(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

}  // namespace

// ---- The program --------------------------------------------------------------------------------

std::string validateVolunteer(const std::string& v) {
  if (v.empty()) return "volunteer: must not be empty (1..64 characters of A-Z a-z 0-9 _ . -)";
  if (v.size() > 64) return "volunteer: " + std::to_string(v.size()) + " characters, at most 64";
  for (char c : v) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) {
      const auto u = static_cast<unsigned char>(c);
      std::string shown = u >= 0x20 && u < 0x7f ? std::string("'") + c + "'" : "byte 0x" + [u] {
        char b[3];
        std::snprintf(b, sizeof b, "%02x", u);
        return std::string(b);
      }();
      return "volunteer: " + shown + " is not allowed (1..64 characters of A-Z a-z 0-9 _ . -)";
    }
  }
  return {};
}

std::string validate(const Program& p, const std::vector<std::string>& scenarios) {
  if (std::string e = validateVolunteer(p.volunteer); !e.empty()) return e;
  if (p.scenario.empty()) return "scenario: must not be empty";
  if (!scenarios.empty() &&
      std::find(scenarios.begin(), scenarios.end(), p.scenario) == scenarios.end()) {
    std::string list;
    for (const std::string& s : scenarios) list += (list.empty() ? "" : ", ") + s;
    return "scenario: no scenario \"" + p.scenario + "\" (" + list + ")";
  }
  if (p.intent != sim::OperatorKind::kGaze && p.intent != sim::OperatorKind::kRc)
    return "intent: must be gaze or rc";
  if (p.practice < 0 || p.practice > kMaxRuns)
    return "practice: " + std::to_string(p.practice) + " is outside 0..20";
  if (p.trials < 0 || p.trials > kMaxRuns)
    return "trials: " + std::to_string(p.trials) + " is outside 0..20";
  if (p.practice == 0 && p.trials == 0)
    return "practice and trials: both 0, there is nothing to fly";
  if (p.time_limit_s &&
      !(std::isfinite(*p.time_limit_s) && *p.time_limit_s > 0.0 && *p.time_limit_s <= 86400.0)) {
    return "time_limit_s: must be a positive number of seconds, at most 86400 (a day)";
  }
  if (p.consent.size() > 200) return "consent: at most 200 characters";
  return {};
}

session::FlightOptions flightOptions(const Program& p) {
  session::FlightOptions o;
  o.intent = p.intent;
  o.perception_aware = p.perception_aware;
  o.time_limit_s = p.time_limit_s;
  return o;
}

// ---- Rows ---------------------------------------------------------------------------------------

std::string isoUtc(std::uint64_t ns) {
  const auto seconds = static_cast<std::time_t>(ns / 1000000000ull);
  const auto ms = static_cast<unsigned>((ns / 1000000ull) % 1000ull);
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03uZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, ms);
  return buf;
}

ResultRow resultRow(const Program& program, const RunRef& run, const session::FlightReport& report,
                    const std::string& end, std::uint64_t started_at_ns) {
  const eval::TrialMetrics& m = report.metrics;
  ResultRow r;
  r.volunteer = program.volunteer;
  r.scenario = report.scenario;
  r.intent = sim::toString(report.options.intent);
  r.perception_aware = report.options.perception_aware;
  r.phase = run.phase;
  r.index = run.index;
  r.end = end;
  r.started_at = isoUtc(started_at_ns);
  r.success_rate = m.success_rate;
  r.passed = m.passed;
  r.total = m.total;
  r.topological_stability = m.topological_stability;
  r.switches = m.switches;
  r.finish_time_s = m.finish_time_s;
  r.collisions = m.collisions;
  r.min_clearance_m = m.min_clearance_m;
  r.first_seen_ids = m.first_seen_ids;
  r.first_seen_each_m = m.first_seen_m;
  for (const auto& d : m.first_seen_m) {
    if (d && (!r.first_seen_m || *d < *r.first_seen_m)) r.first_seen_m = d;
  }
  r.mean_speed_mps = m.mean_speed;
  r.mean_desired_speed_mps = m.mean_desired_speed;
  r.max_speed_mps = m.max_speed;
  r.sim_time_s = report.sim_time_s;
  r.flight = report.flight;
  return r;
}

std::string describe(const ResultRow& row, const Program& program) {
  const int of = row.phase == "practice" ? program.practice : program.trials;
  char buf[200];
  const std::string head =
      row.phase + " " + std::to_string(row.index) + " of " + std::to_string(of) + ": ";
  if (row.end == "finished") {
    std::snprintf(buf, sizeof buf, "finished in %.1f s",
                  row.finish_time_s.value_or(row.sim_time_s));
  } else if (row.end == "time limit") {
    std::snprintf(buf, sizeof buf, "time limit %g s reached", row.sim_time_s);
  } else {
    std::snprintf(buf, sizeof buf, "%s at %.1f s", row.end.c_str(), row.sim_time_s);
  }
  return head + buf + ", " + std::to_string(row.passed) + "/" + std::to_string(row.total) +
         " passed";
}

std::string resultRowJson(const ResultRow& r) {
  json each = json::array();
  for (const auto& d : r.first_seen_each_m) each.push_back(optionalJson(d));
  return json{{"volunteer", r.volunteer},
              {"scenario", r.scenario},
              {"intent", r.intent},
              {"perception_aware", r.perception_aware},
              {"phase", r.phase},
              {"index", r.index},
              {"end", r.end},
              {"started_at", r.started_at},
              {"success_rate", optionalJson(r.success_rate)},
              {"passed", r.passed},
              {"total", r.total},
              {"topological_stability", optionalJson(r.topological_stability)},
              {"switches", r.switches},
              {"finish_time_s", optionalJson(r.finish_time_s)},
              {"collisions", r.collisions},
              {"min_clearance_m", optionalJson(r.min_clearance_m)},
              {"first_seen_m", optionalJson(r.first_seen_m)},
              {"first_seen_ids", r.first_seen_ids},
              {"first_seen_each_m", each},
              {"mean_speed_mps", optionalJson(r.mean_speed_mps)},
              {"mean_desired_speed_mps", optionalJson(r.mean_desired_speed_mps)},
              {"max_speed_mps", r.max_speed_mps},
              {"sim_time_s", r.sim_time_s},
              {"flight", r.flight},
              {"recording", r.recording}}
      .dump();
}

std::optional<ResultRow> parseResultRow(std::string_view line, std::string& error) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(line);
  } catch (const nlohmann::json::exception& e) {
    error = std::string("not JSON: ") + e.what();
    return std::nullopt;
  }
  if (!j.is_object()) {
    error = "expected a JSON object";
    return std::nullopt;
  }
  try {
    const fields::Field in(j);
    constexpr int kMaxCount = 1000000000;
    ResultRow r;
    const fields::Field volunteer = in["volunteer"];
    r.volunteer = volunteer.string();
    if (std::string e = validateVolunteer(r.volunteer); !e.empty()) {
      volunteer.fail(e.substr(std::string("volunteer: ").size()));
    }
    r.scenario = in["scenario"].string();
    r.intent = kIntents[in["intent"].oneOf(kIntents)];
    r.perception_aware = in["perception_aware"].boolean();
    r.phase = kPhases[in["phase"].oneOf(kPhases)];
    r.index = in["index"].integer(1, kMaxCount);
    r.end = kEnds[in["end"].oneOf(kEnds)];
    r.started_at = in["started_at"].string();
    r.success_rate = in["success_rate"].nullableNumber();
    r.passed = in["passed"].integer(0, kMaxCount);
    r.total = in["total"].integer(0, kMaxCount);
    r.topological_stability = in["topological_stability"].nullableNumber();
    r.switches = in["switches"].integer(0, kMaxCount);
    r.finish_time_s = in["finish_time_s"].nullableNumber();
    r.collisions = in["collisions"].integer(0, kMaxCount);
    r.min_clearance_m = in["min_clearance_m"].nullableNumber();
    r.first_seen_m = in["first_seen_m"].nullableNumber();
    in["first_seen_ids"].each(
        [&](const fields::Field& id) { r.first_seen_ids.push_back(id.string()); });
    in["first_seen_each_m"].each(
        [&](const fields::Field& d) { r.first_seen_each_m.push_back(d.nullableNumber()); });
    r.mean_speed_mps = in["mean_speed_mps"].nullableNumber();
    r.mean_desired_speed_mps = in["mean_desired_speed_mps"].nullableNumber();
    r.max_speed_mps = in["max_speed_mps"].number();
    r.sim_time_s = in["sim_time_s"].number();
    r.flight = in["flight"].integer(0, kMaxCount);
    if (const auto rec = in.find("recording")) r.recording = rec->string();  // (older rows: none)
    return r;
  } catch (const fields::FieldError& e) {
    error = e.what();
    return std::nullopt;
  }
}

std::string programJson(const Program& p) {
  return json{{"volunteer", p.volunteer},
              {"scenario", p.scenario},
              {"intent", sim::toString(p.intent)},
              {"perception_aware", p.perception_aware},
              {"practice", p.practice},
              {"trials", p.trials},
              {"time_limit_s", optionalJson(p.time_limit_s)},
              {"consent", p.consent}}
      .dump();
}

std::string trainingStatusJson(const TrainingStatus& s) {
  return json{{"active", s.active},
              {"program", s.program ? json::parse(programJson(*s.program)) : json(nullptr)},
              {"phase", s.current ? json(s.current->phase) : json(nullptr)},
              {"index", s.current ? json(s.current->index) : json(nullptr)},
              {"practice_done", s.practice_done},
              {"trials_done", s.trials_done},
              {"running", s.running},
              {"complete", s.complete},
              {"next", runJson(s.next)},
              {"last", s.last ? json::parse(resultRowJson(*s.last)) : json(nullptr)}}
      .dump();
}

std::string summaryJson(const std::vector<VolunteerSummary>& summary) {
  json out = json::array();
  for (const VolunteerSummary& v : summary) {
    out.push_back({{"volunteer", v.volunteer},
                   {"trials", v.trials},
                   {"aborted", v.aborted},
                   {"success_rate_mean", optionalJson(v.success_rate_mean)},
                   {"stability_mean", optionalJson(v.stability_mean)},
                   {"finished", v.finished},
                   {"finish_time_mean_s", optionalJson(v.finish_time_mean_s)},
                   {"collisions_total", v.collisions_total},
                   {"first_seen_mean_m", optionalJson(v.first_seen_mean_m)}});
  }
  return out.dump();
}

std::string trainingStatusSchema() {
  const json nullable_number = {{"type", {"number", "null"}}};
  const json run = {{"type", {"object", "null"}},
                    {"properties",
                     {{"phase", {{"type", "string"}, {"enum", {"practice", "trial"}}}},
                      {"index", {{"type", "integer"}}}}}};
  const json program = {{"type", {"object", "null"}},
                        {"properties",
                         {{"volunteer", {{"type", "string"}}},
                          {"scenario", {{"type", "string"}}},
                          {"intent", {{"type", "string"}, {"enum", {"gaze", "rc"}}}},
                          {"perception_aware", {{"type", "boolean"}}},
                          {"practice", {{"type", "integer"}}},
                          {"trials", {{"type", "integer"}}},
                          {"time_limit_s", nullable_number},
                          {"consent", {{"type", "string"}}}}}};
  const json row = {
      {"type", {"object", "null"}},
      {"properties",
       {{"volunteer", {{"type", "string"}}},
        {"scenario", {{"type", "string"}}},
        {"intent", {{"type", "string"}}},
        {"perception_aware", {{"type", "boolean"}}},
        {"phase", {{"type", "string"}}},
        {"index", {{"type", "integer"}}},
        {"end", {{"type", "string"}, {"enum", {"finished", "time limit", "aborted"}}}},
        {"started_at", {{"type", "string"}, {"format", "date-time"}}},
        {"success_rate", nullable_number},
        {"passed", {{"type", "integer"}}},
        {"total", {{"type", "integer"}}},
        {"topological_stability", nullable_number},
        {"switches", {{"type", "integer"}}},
        {"finish_time_s", nullable_number},
        {"collisions", {{"type", "integer"}}},
        {"min_clearance_m", nullable_number},
        {"first_seen_m", nullable_number},
        {"first_seen_ids", {{"type", "array"}, {"items", {{"type", "string"}}}}},
        {"first_seen_each_m", {{"type", "array"}, {"items", nullable_number}}},
        {"mean_speed_mps", nullable_number},
        {"mean_desired_speed_mps", nullable_number},
        {"max_speed_mps", {{"type", "number"}}},
        {"sim_time_s", {{"type", "number"}}},
        {"flight", {{"type", "integer"}}},
        {"recording", {{"type", "string"}}}}}};
  return json{
      {"title", "The volunteer training program: what runs, what comes next, the last result"},
      {"type", "object"},
      {"properties",
       {{"active", {{"type", "boolean"}}},
        {"program", program},
        {"phase", {{"type", {"string", "null"}}}},
        {"index", {{"type", {"integer", "null"}}}},
        {"practice_done", {{"type", "integer"}}},
        {"trials_done", {{"type", "integer"}}},
        {"running", {{"type", "boolean"}}},
        {"complete", {{"type", "boolean"}}},
        {"next", run},
        {"last", row}}}}
      .dump();
}

// ---- CSV ----------------------------------------------------------------------------------------

std::string csvField(std::string_view f) {
  if (f.find_first_of(",\"\r\n") == std::string_view::npos) return std::string(f);
  std::string out = "\"";
  for (char c : f) {
    if (c == '"') out += '"';
    out += c;
  }
  out += '"';
  return out;
}

std::string resultsCsv(const std::vector<ResultRow>& rows) {
  static const char* const kHeader[] = {"volunteer",
                                        "scenario",
                                        "intent",
                                        "perception_aware",
                                        "phase",
                                        "index",
                                        "end",
                                        "started_at",
                                        "success_rate",
                                        "passed",
                                        "total",
                                        "topological_stability",
                                        "switches",
                                        "finish_time_s",
                                        "collisions",
                                        "min_clearance_m",
                                        "first_seen_m",
                                        "first_seen_ids",
                                        "mean_speed_mps",
                                        "mean_desired_speed_mps",
                                        "max_speed_mps",
                                        "sim_time_s",
                                        "flight",
                                        "recording"};
  std::string out;
  auto line = [&](const std::vector<std::string>& fields) {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (i > 0) out += ',';
      out += csvField(fields[i]);
    }
    out += "\r\n";
  };
  line(std::vector<std::string>(std::begin(kHeader), std::end(kHeader)));
  for (const ResultRow& r : rows) {
    std::string ids;
    for (const std::string& id : r.first_seen_ids) ids += (ids.empty() ? "" : ";") + id;
    line({r.volunteer,
          r.scenario,
          r.intent,
          r.perception_aware ? "true" : "false",
          r.phase,
          std::to_string(r.index),
          r.end,
          r.started_at,
          optionalText(r.success_rate),
          std::to_string(r.passed),
          std::to_string(r.total),
          optionalText(r.topological_stability),
          std::to_string(r.switches),
          optionalText(r.finish_time_s),
          std::to_string(r.collisions),
          optionalText(r.min_clearance_m),
          optionalText(r.first_seen_m),
          ids,
          optionalText(r.mean_speed_mps),
          optionalText(r.mean_desired_speed_mps),
          numberText(r.max_speed_mps),
          numberText(r.sim_time_s),
          std::to_string(r.flight),
          r.recording});
  }
  return out;
}

// ---- Training -----------------------------------------------------------------------------------

Training::Training(const std::filesystem::path& results_dir) {
  std::error_code ec;
  std::filesystem::create_directories(results_dir, ec);
  if (ec || !std::filesystem::is_directory(results_dir)) {
    throw std::runtime_error("cannot create the results folder " + results_dir.string() + ": " +
                             (ec ? ec.message() : std::string("not a directory")));
  }
  file_ = results_dir / kFileName;
  if (!std::filesystem::exists(file_, ec)) return;
  std::ifstream in(file_, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + file_.string());
  std::string text;
  int number = 0;
  while (std::getline(in, text)) {
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.find_first_not_of(" \t") == std::string::npos) continue;  // a blank line is no row
    std::string error;
    if (auto row = parseResultRow(text, error)) {
      rows_.push_back(std::move(*row));
    } else {
      warnings_.push_back(file_.filename().string() + ":" + std::to_string(number) + ": " + error +
                          " (skipped; the line stays in the file)");
    }
  }
  if (in.bad()) throw std::runtime_error("cannot read " + file_.string());
}

std::string Training::begin(const Program& program, const std::vector<std::string>& scenarios) {
  if (std::string e = validate(program, scenarios); !e.empty()) return e;
  std::lock_guard lock(mutex_);
  if (running_flight_) return "a run is running: abort it first";
  program_ = program;
  practice_done_ = trials_done_ = 0;
  current_.reset();
  last_.reset();
  return {};
}

std::optional<RunRef> Training::nextLocked() const {
  if (!program_) return std::nullopt;
  if (practice_done_ < program_->practice) return RunRef{"practice", practice_done_ + 1};
  if (trials_done_ < program_->trials) return RunRef{"trial", trials_done_ + 1};
  return std::nullopt;
}

std::optional<RunRef> Training::next() const {
  std::lock_guard lock(mutex_);
  return nextLocked();
}

std::string Training::startRun(int flight, std::uint64_t started_at_ns) {
  std::lock_guard lock(mutex_);
  if (!program_) return "no training program (training_begin first)";
  if (running_flight_)
    return current_->phase + " " + std::to_string(current_->index) +
           " is running (training_abort to end it)";
  const std::optional<RunRef> n = nextLocked();
  if (!n)
    return "the program is complete (" + std::to_string(trials_done_) +
           " trials recorded): training_end or training_begin";
  current_ = n;
  running_flight_ = flight;
  run_started_ns_ = started_at_ns;
  return {};
}

bool Training::running() const {
  std::lock_guard lock(mutex_);
  return running_flight_.has_value();
}

std::optional<int> Training::runningFlight() const {
  std::lock_guard lock(mutex_);
  return running_flight_;
}

std::optional<ResultRow> Training::recordLocked(const session::FlightReport& report, bool aborted,
                                                const std::string& recording) {
  if (!running_flight_ || !program_ || *running_flight_ != report.flight) return std::nullopt;
  const bool ended = report.end == "finished" || report.end == "time limit";
  const std::string end = ended ? report.end : (aborted ? "aborted" : "");
  if (end.empty()) return std::nullopt;  // (a report of a flight still going, and no abort)
  ResultRow row = resultRow(*program_, *current_, report, end, run_started_ns_);
  row.recording = recording;
  running_flight_.reset();
  if (end != "aborted") (current_->phase == "practice" ? practice_done_ : trials_done_)++;
  rows_.push_back(row);
  last_ = row;
  // Append one line; a file that does not end in a newline (a line cut short) gets one first.
  bool needs_newline = false;
  {
    std::ifstream tail(file_, std::ios::binary | std::ios::ate);
    if (tail && tail.tellg() > 0) {
      tail.seekg(-1, std::ios::end);
      needs_newline = tail.get() != '\n';
    }
  }
  std::ofstream out(file_, std::ios::binary | std::ios::app);
  if (needs_newline) out << '\n';
  out << resultRowJson(row) << '\n';
  out.flush();
  if (!out)
    throw std::runtime_error("cannot append the result to " + file_.string() +
                             " (kept in memory until the server stops)");
  return row;
}

std::optional<ResultRow> Training::record(const session::FlightReport& report,
                                          const std::string& recording) {
  std::lock_guard lock(mutex_);
  return recordLocked(report, false, recording);
}

std::optional<ResultRow> Training::abort(const session::FlightReport& report,
                                         const std::string& recording) {
  std::lock_guard lock(mutex_);
  return recordLocked(report, true, recording);
}

void Training::end() {
  std::lock_guard lock(mutex_);
  program_.reset();
  current_.reset();
  running_flight_.reset();
  practice_done_ = trials_done_ = 0;
}

TrainingStatus Training::status() const {
  std::lock_guard lock(mutex_);
  TrainingStatus s;
  s.active = program_.has_value();
  s.program = program_;
  s.current = current_;
  s.practice_done = practice_done_;
  s.trials_done = trials_done_;
  s.running = running_flight_.has_value();
  s.complete = program_ && !nextLocked() && !running_flight_;
  s.next = running_flight_ ? std::nullopt : nextLocked();
  s.last = last_;
  return s;
}

std::vector<ResultRow> Training::rows(const std::string& volunteer) const {
  std::lock_guard lock(mutex_);
  if (volunteer.empty()) return rows_;
  std::vector<ResultRow> out;
  for (const ResultRow& r : rows_) {
    if (r.volunteer == volunteer) out.push_back(r);
  }
  return out;
}

std::vector<VolunteerSummary> Training::summary(const std::string& volunteer) const {
  struct Acc {
    VolunteerSummary s;
    std::vector<double> success, stability, finish, first_seen;
  };
  std::map<std::string, Acc> by;
  for (const ResultRow& r : rows(volunteer)) {
    Acc& a = by[r.volunteer];
    a.s.volunteer = r.volunteer;
    if (r.phase != "trial") continue;
    if (r.end == "aborted") {
      ++a.s.aborted;
      continue;
    }
    ++a.s.trials;
    if (r.success_rate) a.success.push_back(*r.success_rate);
    if (r.topological_stability) a.stability.push_back(*r.topological_stability);
    if (r.end == "finished") {
      ++a.s.finished;
      if (r.finish_time_s) a.finish.push_back(*r.finish_time_s);
    }
    a.s.collisions_total += r.collisions;
    if (r.first_seen_m) a.first_seen.push_back(*r.first_seen_m);
  }
  std::vector<VolunteerSummary> out;
  for (auto& [name, a] : by) {
    a.s.success_rate_mean = mean(a.success);
    a.s.stability_mean = mean(a.stability);
    a.s.finish_time_mean_s = mean(a.finish);
    a.s.first_seen_mean_m = mean(a.first_seen);
    out.push_back(a.s);
  }
  return out;
}

std::string Training::csv(const std::string& volunteer) const {
  return resultsCsv(rows(volunteer));
}

}  // namespace gpa::training
