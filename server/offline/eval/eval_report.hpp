// gpa-eval's report: each trial as a JSON object, the summary over the trials and the printed
// table, all computed from the trials' JSON, so that one run and the merge of its shards
// (gpa-eval --shard K/N, gpa-eval merge) give the same summary to the bit. nlohmann-json's full
// header stays in the .cpp.
#pragma once

#include <cstdio>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "server/offline/eval/trial.hpp"

namespace gpa::eval {

// One trial's metrics and counts (server/README.md, gpa-eval's --json), with its index in the run.
nlohmann::json trialJson(const TrialResult& result, int index);

// Each key averaged over the trials that have it; T_s pooled over every element of every trial
// (sum N_sum / sum N_switch, the paper's ratio over the whole experiment).
nlohmann::json summaryJson(const nlohmann::json& trials);

// The table of the trials and the summary line, as gpa-eval prints them.
void printTrials(std::FILE* out, const nlohmann::json& trials);
void printSummary(std::FILE* out, const nlohmann::json& trials, const nlohmann::json& summary);

}  // namespace gpa::eval
