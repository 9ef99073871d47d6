// A replan problem (gpa-plan's replan mode; gpa-server's and gpa-eval's replan snapshots) read
// into the planner facade it poses, for callers that replan it themselves (the replan benchmark):
// the planner with its local grid as the problem gives it (saved voxels, or frames fused), and
// the request its next replan() takes. The same code as `gpa-plan FILE`'s replan mode.
#pragma once

#include <filesystem>
#include <memory>

#include "planner/planner/planner.hpp"

namespace gpa::server {

struct ReplanProblem {
  std::unique_ptr<planner::Planner> planner;
  geometry::DepthImage depth;      // the problem's frame
  planner::ReplanRequest request;  // request.depth points to depth
};

// `config`: the optimiser config the problem's own "optimizer" settings apply over. Files the
// problem names are read relative to its folder. Throws InputError naming the file and the field.
std::unique_ptr<ReplanProblem> readReplanProblem(const std::filesystem::path& file,
                                                 const traj::OptimizerConfig& config = {});

}  // namespace gpa::server
