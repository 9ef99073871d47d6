#include "server/onboard/app/gaze_validation.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace gpa::app {

GazeValidation::GazeValidation(const geometry::PinholeIntrinsics& fpv, GazeValidationConfig config)
    : fpv_(fpv), config_(config) {}

std::vector<GazeValidation::Target> GazeValidation::nineTargets() {
  std::vector<Target> t;
  for (double v : {0.1, 0.5, 0.9})
    for (double u : {0.1, 0.5, 0.9}) t.push_back({u, v});
  return t;
}

void GazeValidation::begin() {
  std::lock_guard lock(mutex_);
  active_ = true;
  shown_.clear();
  samples_.clear();
}

bool GazeValidation::active() const {
  std::lock_guard lock(mutex_);
  return active_;
}

std::string GazeValidation::show(int index, double now) {
  const int n = static_cast<int>(nineTargets().size());
  if (index < 0 || index >= n)
    return "index: " + std::to_string(index) + " is outside 0.." + std::to_string(n - 1);
  std::lock_guard lock(mutex_);
  if (!active_) return "no validation has begun (gaze_validation_begin)";
  if (!shown_.empty()) shown_.back().until = now;
  shown_.push_back({index, now, std::numeric_limits<double>::infinity()});
  return {};
}

void GazeValidation::record(double u, double v, double confidence, double t) {
  std::lock_guard lock(mutex_);
  if (!active_ || shown_.empty() || samples_.size() >= 100000) return;
  samples_.push_back({u, v, confidence, t});
}

double GazeValidation::angleDeg(double u0, double v0, double u1, double v1) const {
  // The pixel centres' rays (u W - 0.5, as the session maps the normalised image to pixels).
  auto ray = [&](double u, double v) {
    return Eigen::Vector3d((u * fpv_.width - 0.5 - fpv_.cx) / fpv_.fx,
                           (v * fpv_.height - 0.5 - fpv_.cy) / fpv_.fy, 1.0)
        .normalized();
  };
  const double c = std::clamp(ray(u0, v0).dot(ray(u1, v1)), -1.0, 1.0);
  return std::acos(c) * 180.0 / std::numbers::pi;
}

std::optional<GazeValidation::Result> GazeValidation::finish(double now) {
  std::vector<Shown> shown;
  std::vector<Sample> samples;
  {
    std::lock_guard lock(mutex_);
    if (!active_) return std::nullopt;
    active_ = false;
    if (!shown_.empty()) shown_.back().until = now;
    shown.swap(shown_);
    samples.swap(samples_);
  }
  const std::vector<Target> targets = nineTargets();
  Result r;
  double error_sum = 0.0, precision_sum = 0.0;
  int looked = 0, pairs = 0;
  for (const Shown& s : shown) {
    TargetResult t;
    t.target = targets[static_cast<std::size_t>(s.index)];
    double su = 0.0, sv = 0.0;
    const Sample* previous = nullptr;
    for (const Sample& x : samples) {
      if (x.t < s.from + config_.settle_s || x.t >= s.until) continue;
      if (!(x.confidence >= config_.min_confidence)) continue;
      ++t.samples;
      su += x.u;
      sv += x.v;
      if (previous != nullptr) {
        const double a = angleDeg(previous->u, previous->v, x.u, x.v);
        precision_sum += a * a;
        ++pairs;
      }
      previous = &x;
    }
    if (t.samples >= config_.min_samples) {
      t.error_deg = angleDeg(t.target.u, t.target.v, su / t.samples, sv / t.samples);
      error_sum += *t.error_deg;
      ++looked;
    }
    r.samples += t.samples;
    r.targets.push_back(t);
  }
  if (looked > 0) r.accuracy_deg = error_sum / looked;
  if (pairs > 0) r.precision_deg = std::sqrt(precision_sum / pairs);
  return r;
}

}  // namespace gpa::app
