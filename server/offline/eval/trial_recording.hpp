// One gpa-eval trial recorded into an MCAP file (gpa-eval --record DIR), as gpa-server records a
// flight, of what a headless trial has: what the runtime consumed and commanded (the session's
// input taps: gaze or sticks, throttle, depth frames with their poses, the vehicle state at the
// control rate, setpoints), every replan's statistics (/plan/stats), metadata (the trial: scenario,
// seed, operator, J_vis, desired speed, time limit; the result) and the scenario file. Times are
// the trial's simulation time (ns from 0): a seed gives the same messages every time.
#pragma once

#include <filesystem>
#include <memory>

#include "hardware/sim/scenario.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/onboard/record/recording.hpp"
#include "server/onboard/runtime/runtime.hpp"
#include "server/onboard/session/input_taps.hpp"

namespace gpa::eval {

class TrialRecording {
 public:
  // Throws mcap::McapError naming the file when it cannot be created.
  TrialRecording(const std::filesystem::path& file, const sim::Scenario& scenario,
                 const TrialConfig& config, double desired_speed);
  // Where the taps send their messages (the trial wraps its sources in them).
  const session::TapOutput& taps() const { return taps_; }
  // The runtime's whole config and cameras (attachment config/flight.json), once it is built.
  void attachFlightConfig(const runtime::Runtime& runtime);
  void replans(const runtime::Runtime& runtime);  // /plan/stats of the replans since the last call
  // The result's metadata, then the summary and footer; "" or the write error.
  std::string finish(const TrialResult& result);

 private:
  std::unique_ptr<record::Recording> recording_;
  std::array<std::size_t, session::kTopicCount> channel_{};
  session::Sink sink_;
  session::Wanted wanted_;
  std::uint64_t epoch_ns_ = 0;
  session::TapOutput taps_;
  std::size_t replans_seen_ = 0;
};

}  // namespace gpa::eval
