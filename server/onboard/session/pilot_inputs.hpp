// The pilot's gaze, throttle and sticks as the runtime polls them: samples pushed from the
// network (any thread) wait in small mutexed slots, stamped by the caller with the flight's
// simulation clock. One PilotInputs holds all three; PilotThrottle and PilotSticks are its
// throttle and sticks halves as the link interfaces the runtime takes (link::GazeSource,
// ThrottleSource and SticksSource each have a poll()).
#pragma once

#include <deque>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "planner/geometry/camera.hpp"

namespace gpa::session {

class PilotInputs final : public link::GazeSource {
 public:
  explicit PilotInputs(const geometry::CameraModel& fpv);

  // u, v: the FPV image normalised (0..1, origin top-left), kept as pixel centres; at most 512
  // samples wait between polls (about 4 s of a 120 Hz tracker), the oldest dropped first.
  void pushGaze(double u, double v, double confidence, double now);
  void pushThrottle(double value, double now);      // the newest replaces one not yet polled
  void pushSticks(const intent::RcSticks& sticks);  // the same; the runtime stamps it on poll

  std::vector<intent::GazeSample> poll(double now) override;  // every waiting sample, oldest first
  std::optional<intent::RcSticks> pollSticks();               // the newest, once
  std::optional<link::ThrottleSample> pollThrottle();         // the newest, once
  std::optional<intent::GazeSample> lastGaze() const;         // the newest ever pushed

  // The gaze pushed with capture times in (now - 1 s, now]: samples a second and their mean
  // confidence (none without samples), for the console's gaze readings.
  struct GazeActivity {
    double rate_hz = 0.0;
    std::optional<double> confidence;
  };
  GazeActivity activity(double now) const;

 private:
  int width_, height_;
  mutable std::mutex mutex_;
  std::deque<intent::GazeSample> gaze_;
  std::optional<link::ThrottleSample> throttle_;
  std::optional<intent::RcSticks> sticks_;
  std::optional<intent::GazeSample> last_gaze_;
  std::deque<std::pair<double, double>> recent_;  // (capture time, confidence), the last second
};

class PilotThrottle final : public link::ThrottleSource {
 public:
  explicit PilotThrottle(PilotInputs& inputs) : inputs_(inputs) {}
  std::optional<link::ThrottleSample> poll(double) override { return inputs_.pollThrottle(); }

 private:
  PilotInputs& inputs_;
};

// An rc flight's intent (FlightOptions::intent).
class PilotSticks final : public link::SticksSource {
 public:
  explicit PilotSticks(PilotInputs& inputs) : inputs_(inputs) {}
  std::optional<intent::RcSticks> poll(double) override { return inputs_.pollSticks(); }

 private:
  PilotInputs& inputs_;
};

}  // namespace gpa::session
