// The accuracy of an eye tracker's gaze on the FPV panel, validated as eye trackers are: the pilot
// looks at known targets on the panel one after another; each target's samples, once a settle
// time after it appeared has passed (the saccade to it left out) and with enough confidence, are
// compared with it as angles in the FPV camera's field of view (the angle between the pixels' rays,
// from the intrinsics). Accuracy: the mean over the targets of the angle between each target and
// its samples' mean. Precision: the RMS of the angles between successive samples (both as in
// Holmqvist et al., "Eye tracking: a comprehensive guide", and Pupil Capture's own validation).
// Thread-safe (the samples come from the eye tracker's thread, the targets from the services).
#pragma once

#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "planner/geometry/camera.hpp"

namespace gpa::app {

struct GazeValidationConfig {
  double dwell_s = 1.5;         // how long the console shows each target
  double settle_s = 0.5;        // after a target appears: the saccade to it, left out
  double min_confidence = 0.6;  // samples below it (blinks) are left out
  int min_samples = 5;          // a target with fewer has no error (it was not looked at)
};

class GazeValidation {
 public:
  struct Target {
    double u = 0.5, v = 0.5;  // the FPV image, normalised (0..1, origin top-left)
  };
  struct TargetResult {
    Target target;
    int samples = 0;
    std::optional<double> error_deg;
  };
  struct Result {
    std::vector<TargetResult> targets;
    std::optional<double> accuracy_deg, precision_deg;  // none without a target looked at
    int samples = 0;
  };

  explicit GazeValidation(const geometry::PinholeIntrinsics& fpv, GazeValidationConfig config = {});
  const GazeValidationConfig& config() const { return config_; }

  // The nine targets of a validation: a 3 x 3 grid at 10 %, 50 % and 90 % of the panel, row by row.
  static std::vector<Target> nineTargets();

  void begin();  // a new validation: no target shown yet
  bool active() const;
  // Target `index` of nineTargets() appears at time `now` (the one before it ends); "" or why not.
  std::string show(int index, double now);
  // A gaze sample captured at time t (the clock of show()); kept while a target shows.
  void record(double u, double v, double confidence, double t);
  // Ends the validation at `now` and computes it; none when no validation was begun.
  std::optional<Result> finish(double now);

  // The angle (degrees) between the rays of two normalised image points.
  double angleDeg(double u0, double v0, double u1, double v1) const;

 private:
  struct Shown {
    int index = 0;
    double from = 0.0, until = 0.0;
  };
  struct Sample {
    double u, v, confidence, t;
  };

  geometry::PinholeIntrinsics fpv_;
  GazeValidationConfig config_;
  mutable std::mutex mutex_;
  bool active_ = false;
  std::vector<Shown> shown_;
  std::vector<Sample> samples_;
};

}  // namespace gpa::app
