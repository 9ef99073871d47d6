// gpa-eval experiment NAME: one of the paper's experiments (Sec. VI) with its baseline, over N
// seeds, every arm with the same scenario, seeds, operator error budget, map, runtime and
// planner but for what the arm names. For each metric it prints each arm's mean with a 95 %
// confidence interval (Student's t over the trials; a bootstrap over trials for the pooled
// T_s), the paired difference where the arms share their seeds, and the paper's own result
// beside it; it writes the trials' data (data.json) and SVG plots into the output folder.
#pragma once

#include <cstdint>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

namespace gpa::eval {

struct ExperimentOptions {
  std::string name;
  int seeds = 10;                    // trials per arm
  std::uint32_t seed = 101;          // trial k of every arm uses seed + k
  int jobs = 0;                      // threads (0: the cores)
  std::string out_dir;               // "": experiment-<name>
  std::string operator_config;       // a file, or "" for the defaults
  std::optional<double> time_limit;  // s; shortens every trial (smoke runs)
  bool quiet = false;
};

// The presets, in the order gpa-eval lists them.
std::vector<std::string> experimentNames();

// Runs one preset. Prints the report to `out`, errors to stderr; returns the exit code (0 ok,
// 1 a trial failed or a file could not be written, 2 a bad option).
int runExperiment(const ExperimentOptions& options, std::FILE* out);

// A mean with its two-sided 95 % interval (Student's t, n - 1 degrees of freedom); the bounds
// are empty for fewer than two values.
struct Interval {
  double mean = 0.0;
  std::optional<double> low, high;
  int n = 0;
};
Interval meanInterval(const std::vector<double>& values);

}  // namespace gpa::eval
