// The gaze filter (paper Sec. IV-A): raw gaze samples on the FPV image -> the point the operator
// fixates. It keeps the last `window` samples (10 in the paper), rejects blinks (invalid or
// low-confidence samples) and glances (a short excursion away from the fixation and back), and
// follows a real shift of fixation once the new point holds for `shift_min_samples` samples and
// `shift_min_duration` seconds. Dispersion-based, in the manner of the I-DT fixation detector.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <deque>
#include <limits>
#include <optional>
#include <string>

namespace gpa::intent {

struct GazeSample {
  double t = 0.0;                                   // capture time, s
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // FPV image pixel (u right, v down)
  double confidence = 1.0;                          // 0..1 (Pupil Core's convention)
};

struct GazeFilterConfig {
  int window = 10;              // samples kept (paper: the last 10)
  double min_confidence = 0.6;  // below: a blink or a lost pupil (Pupil Core's threshold)
  double fixation_radius_px =
      30.0;                   // samples within this of a fixation's centre belong to it
                              // (about 4.5 deg at 387 px focal length; fixation noise ~1 deg)
  int shift_min_samples = 4;  // a new fixation needs this many consecutive samples ...
  double shift_min_duration = 0.04;  // ... spanning at least this long (s); shorter is a glance
  double max_age = 0.3;              // s; no accepted sample this recent -> lost
};

// Empty when valid, else what is wrong ("window: must be at least 2").
std::string validate(const GazeFilterConfig& config);

// fixating: on one point; shifting: the fixation moved to a new point within the window (old
// samples still in it); lost: no accepted sample for max_age (or none yet).
enum class GazeState { kFixating, kShifting, kLost };
const char* toString(GazeState state);

struct FilteredGaze {
  GazeState state = GazeState::kLost;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // the fixation's centre (last known when lost)
  double t = 0.0;                                   // time of the newest sample supporting it
  int support = 0;                                  // window samples within the fixation radius
};

class GazeFilter {
 public:
  explicit GazeFilter(const GazeFilterConfig& config = {});  // throws std::invalid_argument

  // Adds one sample; returns false when it was rejected (a blink: non-finite, low confidence; or
  // older than the newest sample already taken).
  bool add(const GazeSample& sample);
  // The fixation at time `now` (lost when no sample was accepted within max_age before it).
  FilteredGaze estimate(double now) const;

  std::size_t blinksRejected() const { return blinks_; }
  std::size_t outOfOrderRejected() const { return out_of_order_; }
  void reset();

 private:
  void update();

  GazeFilterConfig config_;
  std::deque<GazeSample> window_;
  std::optional<Eigen::Vector2d> fixation_;
  bool shifting_ = false;  // the fixation moved within the window's time span
  double shift_t_ =
      -std::numeric_limits<double>::infinity();  // first sample of the newest fixation
  double fixation_t_ = 0.0;
  int support_ = 0;
  std::size_t blinks_ = 0, out_of_order_ = 0;
};

}  // namespace gpa::intent
