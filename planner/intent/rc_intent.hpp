// The radio: the throttle channel that sets the desired speed (the paper's one-channel
// "accelerator"), and the RC-only intent of the paper's comparison (Sec. VI-C, "the RC method"):
// the direction from the sticks instead of the gaze, the same local target and optimiser behind it.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "planner/geometry/camera.hpp"

namespace gpa::intent {

struct ThrottleConfig {
  double max_speed = 2.0;  // m/s at full throttle (the paper flew at up to 1.97 m/s)
  double deadzone = 0.05;  // throttle below this: no speed, the drone holds its position
};
std::string validate(const ThrottleConfig& config);

// Desired speed (m/s) from the throttle in [0, 1]: 0 inside the dead zone, then linear from 0 to
// max_speed. Throws std::invalid_argument outside [0, 1] or when not finite.
double desiredSpeed(double throttle, const ThrottleConfig& config = {});

// Stick deflections, each in [-1, 1]: roll to the right, pitch forward, climb up (mode 2: the
// right stick carries roll and pitch; climb stands for the vertical command of the RC method).
struct RcSticks {
  double roll = 0.0;
  double pitch = 0.0;
  double climb = 0.0;
};

struct RcIntentConfig {
  double deadzone = 0.1;    // sticks within this radius of centre: no direction
  double frame_hold = 0.2;  // RcFrameHold: a command holds while the sticks stay this near (in
                            // deflection) to where it began; 0: the frame turns with the drone
};
std::string validate(const RcIntentConfig& config);

// The heading (rad, about z from the world x axis) of the body x axis projected on the
// horizontal plane (of the body z axis when x points straight up or down).
double headingOf(const geometry::Pose& pose);

// The RC method's intended direction in the world (unit): pitch along the heading, roll to its
// right, climb up. None when the sticks rest in the dead zone. Throws std::invalid_argument on a
// deflection outside [-1, 1] or a heading that is not finite.
std::optional<Eigen::Vector3d> rcDirection(const RcSticks& sticks, double heading,
                                           const RcIntentConfig& config = {});
// ... about the pose's heading (headingOf).
std::optional<Eigen::Vector3d> rcDirection(const RcSticks& sticks, const geometry::Pose& pose,
                                           const RcIntentConfig& config = {});

// The frame a pilot reads the sticks in. A pilot who pushes the stick towards something on the
// screen means that direction in the world while the stick stays there: the heading at which a
// command began is held while the sticks stay within frame_hold of the deflection it began with.
// Moving them further, or back into the dead zone, ends the command; the next one takes the
// heading of its moment. (Read about the drone's current heading instead, a held roll keeps
// turning a drone that yaws towards where it flies.)
class RcFrameHold {
 public:
  explicit RcFrameHold(const RcIntentConfig& config = {});  // throws std::invalid_argument
  // The sticks now and the drone's heading now (rad): the heading to read the sticks about.
  double update(const RcSticks& sticks, double heading);
  void reset() { command_.reset(); }

 private:
  struct Command {
    Eigen::Vector3d deflection;  // roll, pitch, climb when it began
    double heading;
  };
  RcIntentConfig config_;
  std::optional<Command> command_;
};

}  // namespace gpa::intent
