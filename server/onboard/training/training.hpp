// Volunteer training sessions (server/README.md, Training: instructors running practice runs and
// recorded trials): a volunteer's program, which run comes next, and the results store.
//
// A program is `practice` practice runs then `trials` recorded trials of one scenario, flown with
// one intent (gaze, or the RC-only baseline) with or without perception awareness. Each run is a
// fresh flight of the session (session.hpp); when it ends (by itself: finished or time limit; or
// aborted by the instructor) its ground-truth metrics become one result row. An aborted run does
// not count: the same run comes next again. After the last trial the program is complete.
//
// The rows are appended, one JSON object a line, to <results_dir>/training-results.jsonl and
// loaded from it at construction; a line that cannot be read is reported (loadWarnings(), with
// its line number), skipped in memory and left in the file: the file is never rewritten. A metric
// with nothing to measure stays null (JSON null, an empty CSV cell), never a made-up number.
//
// Thread-safe (one mutex); no clocks: the caller gives the wall-clock time a run starts.
// nlohmann-json stays in training.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "hardware/sim/operators.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::training {

struct Program {
  std::string volunteer;  // 1..64 characters of A-Z a-z 0-9 _ . -
  std::string scenario;   // a scenario name
  sim::OperatorKind intent = sim::OperatorKind::kGaze;
  bool perception_aware = true;
  int practice = 3;                    // practice runs, 0..20
  int trials = 3;                      // recorded trials, 0..20 (not both 0)
  std::optional<double> time_limit_s;  // default: the scenario's
  std::string consent;  // how the volunteer's consent was recorded (a form's reference); "": none
};
// "" when valid, else what is wrong, naming the field. `scenarios`: the known scenario names
// (empty: any non-empty name).
std::string validate(const Program& program, const std::vector<std::string>& scenarios = {});
std::string validateVolunteer(const std::string& volunteer);
session::FlightOptions flightOptions(const Program& program);

struct RunRef {
  std::string phase;  // "practice" or "trial"
  int index = 1;      // 1..n within the phase
};

struct ResultRow {
  std::string volunteer, scenario;
  std::string intent = "gaze";  // "gaze" or "rc"
  bool perception_aware = true;
  std::string phase;  // "practice" or "trial"
  int index = 1;
  std::string end;         // "finished", "time limit" or "aborted"
  std::string started_at;  // ISO 8601 UTC, e.g. 2024-05-01T12:34:56.789Z
  std::optional<double> success_rate;
  int passed = 0, total = 0;
  std::optional<double> topological_stability;
  int switches = 0;
  std::optional<double> finish_time_s;
  int collisions = 0;
  std::optional<double> min_clearance_m;
  std::optional<double> first_seen_m;       // the minimum over the surprise obstacles seen
  std::vector<std::string> first_seen_ids;  // the surprise obstacles, in world order
  std::vector<std::optional<double>>
      first_seen_each_m;  // ... and each one's (null: never fully in view)
  std::optional<double> mean_speed_mps, mean_desired_speed_mps;
  double max_speed_mps = 0.0;
  double sim_time_s = 0.0;  // how long the run flew (simulation time)
  int flight = 0;           // the session's flight number
  std::string recording;    // its flight recording's file (GET /recordings/download?file=), ""
};

struct VolunteerSummary {  // over the recorded trials (not practice, not aborted runs)
  std::string volunteer;
  int trials = 0;
  int aborted = 0;                          // aborted trials (not in the means)
  std::optional<double> success_rate_mean;  // over the trials with a course
  std::optional<double> stability_mean;     // over the trials with a stability
  int finished = 0;
  std::optional<double> finish_time_mean_s;  // over the finished trials
  int collisions_total = 0;
  std::optional<double> first_seen_mean_m;  // over the trials that saw a surprise obstacle
};

struct TrainingStatus {
  bool active = false;
  std::optional<Program> program;
  std::optional<RunRef>
      current;  // the run running now, else the last one started; none yet: nullopt
  int practice_done = 0, trials_done = 0;  // runs recorded (aborted ones do not count)
  bool running = false, complete = false;
  std::optional<RunRef> next;     // what training_next starts (nullopt: not active or complete)
  std::optional<ResultRow> last;  // the last row recorded
};

class Training {
 public:
  // Creates results_dir if missing and loads its training-results.jsonl. Throws
  // std::runtime_error naming the folder or the file when it cannot.
  explicit Training(const std::filesystem::path& results_dir);

  const std::filesystem::path& resultsFile() const { return file_; }
  // The lines of the file that could not be read ("training-results.jsonl:3: not JSON: ...").
  const std::vector<std::string>& loadWarnings() const { return warnings_; }

  // Begins a program (ending the active one). "" or why not; refused while a run is running.
  std::string begin(const Program& program, const std::vector<std::string>& scenarios = {});
  std::optional<RunRef> next() const;
  // The next run begins as the session's flight `flight`, at wall-clock `started_at_ns`.
  // "" or why not (no program, complete, a run running).
  std::string startRun(int flight, std::uint64_t started_at_ns);
  bool running() const;
  std::optional<int> runningFlight() const;
  // Records the running run from its flight's report (report.flight must be the run's): end as
  // the report says ("finished" or "time limit"). nullopt when no run of that flight is running.
  // Throws std::runtime_error when the row cannot be appended to the file (it is kept in memory).
  // recording: the flight recording's file name, "" when the flight was not recorded.
  std::optional<ResultRow> record(const session::FlightReport& report,
                                  const std::string& recording = {});
  // Records the running run as aborted (a report that says it ended by itself keeps its end).
  std::optional<ResultRow> abort(const session::FlightReport& report,
                                 const std::string& recording = {});
  void end();  // the program ends (results stay); a running run must be aborted first

  TrainingStatus status() const;
  std::vector<ResultRow> rows(
      const std::string& volunteer = "") const;  // "" all; in recorded order
  std::vector<VolunteerSummary> summary(
      const std::string& volunteer = "") const;  // by volunteer name
  std::string csv(const std::string& volunteer = "") const;

 private:
  std::optional<ResultRow> recordLocked(const session::FlightReport& report, bool aborted,
                                        const std::string& recording);
  std::optional<RunRef> nextLocked() const;

  mutable std::mutex mutex_;
  std::filesystem::path file_;
  std::vector<std::string> warnings_;
  std::vector<ResultRow> rows_;
  std::optional<Program> program_;
  int practice_done_ = 0, trials_done_ = 0;
  std::optional<RunRef> current_;
  std::optional<int> running_flight_;
  std::uint64_t run_started_ns_ = 0;
  std::optional<ResultRow> last_;
};

// One result row for a finished flight.
ResultRow resultRow(const Program& program, const RunRef& run, const session::FlightReport& report,
                    const std::string& end, std::uint64_t started_at_ns);
// "practice 1 of 3: finished in 25.1 s, 3/3 passed" (the "training" event).
std::string describe(const ResultRow& row, const Program& program);
std::string isoUtc(std::uint64_t ns_since_epoch);  // 2024-05-01T12:34:56.789Z

// JSON (nlohmann in the .cpp): a row (one line of the file), a row read back ("" error, else
// why), the status (the training_status reply's fields), the summaries, and the status channel's
// JSON Schema (gpa.TrainingStatus).
std::string resultRowJson(const ResultRow& row);
std::optional<ResultRow> parseResultRow(std::string_view line, std::string& error);
std::string programJson(const Program& program);
std::string trainingStatusJson(const TrainingStatus& status);
std::string summaryJson(const std::vector<VolunteerSummary>& summary);
std::string trainingStatusSchema();

// CSV (RFC 4180): a header row, then one row a result, CRLF line ends, a field quoted when it
// holds a comma, a quote, CR or LF (quotes doubled). Nulls are empty cells.
std::string csvField(std::string_view field);
std::string resultsCsv(const std::vector<ResultRow>& rows);

}  // namespace gpa::training
