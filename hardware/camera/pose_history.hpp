// The vehicle's recent poses, so a frame captured a few tens of milliseconds before it is read is
// given the pose it was captured at: position interpolated linearly, attitude by slerp, between
// the recorded poses around the time asked for (the nearest one outside them). Keeps `span_s`.
#pragma once

#include <deque>
#include <optional>
#include <utility>

#include "planner/geometry/camera.hpp"

namespace gpa::camera {

class PoseHistory {
 public:
  explicit PoseHistory(double span_s = 2.0) : span_s_(span_s) {}
  // t must not decrease (an older one is ignored).
  void add(double t, const geometry::Pose& pose);
  std::optional<geometry::Pose> at(double t) const;  // none while empty

 private:
  double span_s_;
  std::deque<std::pair<double, geometry::Pose>> poses_;
};

}  // namespace gpa::camera
