// The console's results page reads what `gpa-eval experiment` wrote: one folder per run of a
// preset, each holding data.json (the arms, their trials and every metric's mean with its 95 %
// interval, beside the paper's result) and SVG plots. This lists those folders and finds their
// files; it only reads, and no name leads out of the folder it names.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

namespace gpa::app {

// Every folder directly in `dir` that holds a data.json, newest data.json first (then by name):
// {name, experiment, title, scenario, seeds, seed, time_limit_s, wall_time_s, note, budget,
//  metrics (each arm's n, mean, low, high and the difference, without the per-trial values),
//  arms (label, operator, planner), plots [{file, url}], data_url}. A data.json that does not
// parse as an experiment's is listed with {name, error} naming what is wrong. A `dir` that does
// not exist lists nothing.
nlohmann::json listExperiments(const std::filesystem::path& dir);

// The path of `file` in experiment folder `name` of `dir` when both are plain names (no '/', no
// "..", not hidden), the folder is one listExperiments lists and the file is its data.json or
// one of its .svg plots; nullopt otherwise.
std::optional<std::filesystem::path> experimentFile(const std::filesystem::path& dir,
                                                    const std::string& name,
                                                    const std::string& file);

// The URL of `file` of experiment `name` (GET /experiments/file?name=..&file=..).
std::string experimentFileUrl(const std::string& name, const std::string& file);

}  // namespace gpa::app
