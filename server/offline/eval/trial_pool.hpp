// Trials side by side: one thread per trial on `jobs` threads; a trial that runs while others have
// finished borrows their cores for its rendering and ESDF (TrialConfig::threads; the results are
// the same for any count). Used by gpa-eval's runs and its experiment presets.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "server/offline/eval/trial.hpp"

namespace gpa::eval {

struct TrialJob {
  TrialConfig config;  // its seed and record_file set
  int index = 0;       // the trial's index in its run (for messages)
};

struct PoolResult {
  std::vector<TrialResult> results;  // in the order of the jobs
  std::vector<std::string> errors;   // "" where the trial ran; else why it did not
  double wall_s = 0.0;
  int jobs = 1;  // threads used
};

// Runs every job (jobs <= 0: one thread per core). `done` (optional) is called after each trial,
// from its thread, under a lock.
PoolResult runTrials(const sim::Scenario& scenario, std::vector<TrialJob> jobs, int threads,
                     const std::function<void(const TrialJob&, const TrialResult&)>& done = {});

}  // namespace gpa::eval
