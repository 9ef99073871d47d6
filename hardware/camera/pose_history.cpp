#include "hardware/camera/pose_history.hpp"

#include <algorithm>

namespace gpa::camera {

void PoseHistory::add(double t, const geometry::Pose& pose) {
  if (!poses_.empty() && t < poses_.back().first) return;
  poses_.emplace_back(t, pose);
  while (poses_.size() > 2 && t - poses_[1].first > span_s_) poses_.pop_front();
}

std::optional<geometry::Pose> PoseHistory::at(double t) const {
  if (poses_.empty()) return std::nullopt;
  if (t <= poses_.front().first) return poses_.front().second;
  if (t >= poses_.back().first) return poses_.back().second;
  const auto after = std::lower_bound(poses_.begin(), poses_.end(), t,
                                      [](const auto& p, double x) { return p.first < x; });
  const auto before = std::prev(after);
  const double span = after->first - before->first;
  const double s = span > 0.0 ? (t - before->first) / span : 1.0;
  geometry::Pose p;
  p.position = (1.0 - s) * before->second.position + s * after->second.position;
  p.orientation = before->second.orientation.slerp(s, after->second.orientation).normalized();
  return p;
}

}  // namespace gpa::camera
