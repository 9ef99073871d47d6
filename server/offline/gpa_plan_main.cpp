// gpa-plan: solves one planning problem given as JSON (a file named on the command line, or
// standard input) and prints the result as JSON on standard output; `gpa-plan replay` re-runs a
// recorded flight's replans (server/offline/plan/flight_replan.hpp). Offline and deterministic.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "server/files/optimizer_config_io.hpp"
#include "server/offline/plan/flight_replan.hpp"
#include "server/offline/plan/plan_io.hpp"

namespace {

constexpr const char* kUsage =
    "usage: gpa-plan [--config FILE] [PROBLEM.json]\n"
    "       gpa-plan replay RECORDING.mcap [--config FILE] [--no-visibility]\n"
    "  Reads one problem (from PROBLEM.json, or standard input when absent or '-'),\n"
    "  writes one JSON result to standard output. Modes: minco, optimize (on analytic\n"
    "  obstacles, depth frames or a .pcd/.bt map), intent (gaze or RC sticks on a depth\n"
    "  image: Algorithm 1's clusters, waypoints, local target, path) and replan (intent,\n"
    "  then the optimiser at the throttle's speed); see server/README.md, gpa-plan.\n"
    "  replay: re-runs the runtime on a recorded flight's inputs (a gpa-server or gpa-eval\n"
    "  recording), with its recorded config, the optimiser config FILE on top of it, or\n"
    "  J_vis off, and reports how each replan and setpoint differs from the recorded one.\n";

// gpa-plan replay FILE [--config F] [--no-visibility]
int replay(int argc, char** argv) {
  std::string file, config_path;
  bool no_visibility = false;
  for (int i = 2; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--config" && i + 1 < argc) {
      config_path = argv[++i];
    } else if (arg == "--no-visibility") {
      no_visibility = true;
    } else if (!arg.empty() && arg[0] != '-' && file.empty()) {
      file = arg;
    } else {
      std::cerr << "gpa-plan replay: unexpected argument " << arg << "\n" << kUsage;
      return 2;
    }
  }
  if (file.empty()) {
    std::cerr << "gpa-plan replay: no recording given\n" << kUsage;
    return 2;
  }
  try {
    const gpa::server::RecordedFlight flight = gpa::server::readRecordedFlight(file);
    gpa::runtime::RuntimeConfig config = flight.config.runtime;
    if (!config_path.empty())
      config.planner.optimizer =
          gpa::server::loadOptimizerConfig(config_path, config.planner.optimizer);
    if (no_visibility) config.planner.optimizer.weights.visibility = 0.0;
    const gpa::server::FlightReplan r = gpa::server::replanFlight(flight, config);
    std::cout << gpa::server::flightReplanJson(flight, r) << "\n";
    std::cerr << "gpa-plan replay: " << r.ticks << " ticks, " << r.replans_identical << " of "
              << r.recorded_replans << " recorded replans and " << r.setpoints_identical
              << " setpoints the same to the bit"
              << (r.config_changes.empty() ? "" : " (config changed)")
              << (r.reproduced ? ": reproduced" : "") << "\n";
    if (!flight.note.empty()) std::cerr << "gpa-plan replay: " << flight.note << "\n";
    return 0;
  } catch (const gpa::server::InputError& e) {
    std::cerr << "gpa-plan replay: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "gpa-plan replay: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "gpa-plan replay: internal error: " << e.what() << "\n";
    return 3;
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "replay") return replay(argc, argv);
  std::string problem_path, config_path;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << kUsage;
      return 0;
    } else if (arg == "--config") {
      if (i + 1 >= argc) {
        std::cerr << "gpa-plan: --config needs a file\n" << kUsage;
        return 2;
      }
      config_path = argv[++i];
    } else if (!arg.empty() && arg[0] == '-' && arg != "-") {
      std::cerr << "gpa-plan: unknown option " << arg << "\n" << kUsage;
      return 2;
    } else if (problem_path.empty()) {
      problem_path = arg;
    } else {
      std::cerr << "gpa-plan: more than one problem file given\n" << kUsage;
      return 2;
    }
  }
  try {
    gpa::traj::OptimizerConfig config;
    if (!config_path.empty()) config = gpa::server::loadOptimizerConfig(config_path);
    std::stringstream text;
    if (problem_path.empty() || problem_path == "-") {
      text << std::cin.rdbuf();
    } else {
      std::ifstream in(problem_path);
      if (!in) {
        std::cerr << "gpa-plan: " << problem_path << ": cannot open problem file\n";
        return 2;
      }
      text << in.rdbuf();
    }
    std::string base_dir;
    if (!problem_path.empty() && problem_path != "-") {
      base_dir = std::filesystem::path(problem_path).parent_path().string();
    }
    std::cout << gpa::server::solvePlanProblem(text.str(), config, base_dir) << "\n";
    return 0;
  } catch (const gpa::server::InputError& e) {
    std::cerr << "gpa-plan: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "gpa-plan: internal error: " << e.what() << "\n";
    return 3;
  }
}
