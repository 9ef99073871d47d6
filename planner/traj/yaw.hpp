// Yaw (paper Sec. III): "to allow the operator to view the intended topology better, we control
// the yaw of the UAV to place the topology around the center of the view". The desired yaw faces
// the topology's focus (the local target, at the end of the topological path along the gaze ray)
// from where the drone is; a tracker limits its rate and acceleration, so the view turns smoothly
// (the authors' code leaves yaw at its start value in simulation).
#pragma once

#include <Eigen/Core>
#include <string>

namespace gpa::traj {

struct YawConfig {
  double max_rate = 2.0;      // rad/s (the authors' alternative mode: 2 pi)
  double max_accel = 6.0;     // rad/s^2 (theirs: 5 pi)
  double min_distance = 0.3;  // m; nearer the focus than this, the yaw holds
};
std::string validate(const YawConfig& config);

// The yaw that looks from p at the focus (horizontal bearing); `hold` when they nearly coincide.
double topologyYaw(const Eigen::Vector3d& p, const Eigen::Vector3d& focus, double hold,
                   const YawConfig& config = {});

// The shortest signed angle a - b, in (-pi, pi].
double angleDifference(double a, double b);

// Rate- and acceleration-limited tracking of a desired yaw: a bang-bang profile that brakes in
// time (the largest rate from which the acceleration limit still stops at the desired yaw).
class YawTracker {
 public:
  explicit YawTracker(const YawConfig& config = {}, double yaw = 0.0)
      : config_(config), yaw_(yaw) {}
  void reset(double yaw, double rate = 0.0) {
    yaw_ = yaw;
    rate_ = rate;
  }
  // Advances by dt toward `desired`; returns the new yaw (wrapped to (-pi, pi]).
  double step(double dt, double desired);
  double yaw() const { return yaw_; }
  double rate() const { return rate_; }

 private:
  YawConfig config_;
  double yaw_ = 0.0, rate_ = 0.0;
};

}  // namespace gpa::traj
