#include "planner/intent/gaze_filter.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gpa::intent {

std::string validate(const GazeFilterConfig& c) {
  if (c.window < 2) return "window: must be at least 2";
  if (!(c.min_confidence >= 0.0 && c.min_confidence <= 1.0))
    return "min_confidence: must lie in [0, 1]";
  if (!(std::isfinite(c.fixation_radius_px) && c.fixation_radius_px > 0.0))
    return "fixation_radius_px: must be positive";
  if (c.shift_min_samples < 1 || c.shift_min_samples > c.window)
    return "shift_min_samples: must lie in [1, window]";
  if (!(std::isfinite(c.shift_min_duration) && c.shift_min_duration >= 0.0))
    return "shift_min_duration: must not be negative";
  if (!(std::isfinite(c.max_age) && c.max_age > 0.0)) return "max_age: must be positive";
  return {};
}

const char* toString(GazeState s) {
  switch (s) {
    case GazeState::kFixating:
      return "fixating";
    case GazeState::kShifting:
      return "shifting";
    case GazeState::kLost:
      return "lost";
  }
  return "unknown";
}

GazeFilter::GazeFilter(const GazeFilterConfig& config) : config_(config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("gaze filter config: " + e);
}

void GazeFilter::reset() {
  window_.clear();
  fixation_.reset();
  shifting_ = false;
  shift_t_ = -std::numeric_limits<double>::infinity();
  support_ = 0;
}

bool GazeFilter::add(const GazeSample& s) {
  if (!std::isfinite(s.t)) {
    ++blinks_;
    return false;
  }
  if (!window_.empty() && s.t < window_.back().t) {
    ++out_of_order_;
    return false;
  }
  if (!s.pixel.allFinite() || !std::isfinite(s.confidence) ||
      s.confidence < config_.min_confidence) {
    ++blinks_;  // a blink (or a lost pupil): it carries no gaze, and must not move the fixation
    return false;
  }
  window_.push_back(s);
  while (static_cast<int>(window_.size()) > config_.window) window_.pop_front();
  update();
  return true;
}

void GazeFilter::update() {
  const double r2 = config_.fixation_radius_px * config_.fixation_radius_px;
  // The newest run of consecutive samples that stay within the radius of their running mean:
  // the candidate fixation the eye is on now.
  int run = 0;
  Eigen::Vector2d run_mean = Eigen::Vector2d::Zero();
  for (auto it = window_.rbegin(); it != window_.rend(); ++it) {
    const Eigen::Vector2d mean = (run_mean * run + it->pixel) / (run + 1);
    if (run > 0 && (it->pixel - run_mean).squaredNorm() > r2) break;
    run_mean = mean;
    ++run;
  }
  const GazeSample& newest = window_.back();
  const GazeSample& run_first = window_[window_.size() - static_cast<std::size_t>(run)];
  const bool run_holds =
      run >= config_.shift_min_samples && newest.t - run_first.t >= config_.shift_min_duration;
  const bool away = !fixation_ || (run_mean - *fixation_).squaredNorm() > r2;
  if (away && run_holds) {  // a real shift: follow it
    fixation_ = run_mean;
    shift_t_ = run_first.t;
  }
  if (!fixation_) return;
  // The fixation's centre: the mean of the window's samples within the radius of it (glances and
  // the old fixation's samples fall outside and do not pull it).
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  int n = 0;
  double t = fixation_t_;
  for (const GazeSample& s : window_) {
    if ((s.pixel - *fixation_).squaredNorm() <= r2) {
      sum += s.pixel;
      ++n;
      t = s.t;
    }
  }
  if (n > 0) {
    fixation_ = sum / n;
    fixation_t_ = t;
  }
  support_ = n;
  // Shifting while the window still holds samples from before the shift.
  shifting_ = window_.front().t < shift_t_;
}

FilteredGaze GazeFilter::estimate(double now) const {
  FilteredGaze out;
  if (!fixation_) return out;
  out.pixel = *fixation_;
  out.t = fixation_t_;
  out.support = support_;
  const bool fresh = !window_.empty() && now - window_.back().t <= config_.max_age;
  out.state = !fresh ? GazeState::kLost : (shifting_ ? GazeState::kShifting : GazeState::kFixating);
  return out;
}

}  // namespace gpa::intent
