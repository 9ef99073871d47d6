// Simulated operators: a person flying the scenario's course by gaze and throttle, and
// the RC-only pilot of the paper's comparison (Sec. VI-C), both seeded and both seeing the true
// world, as a person sees the FPV image.
//
// What they mean to do (CourseFollower): the task's route if the scenario gives one, else the
// course's rings and gates in order, then the goal. A course element is behind them once the
// drone crosses its plane forwards near it (through the opening or not: a miss is a miss), a route
// point once the drone comes within reach of it or passes it.
//
// Where they look (chooseLook): a ring or gate: the centre of its opening, the gap they mean to
// take. A route point or the goal: the direction towards it if a "fat" probe (seven parallel
// rays: the centre, 0.175 and 0.35 m to either side, 0.35 m above and below) is free over the
// look distance, else the free direction nearest to it (yaw steps, then pitch steps, within a
// height band about the aim's), kept while it stays free (a person commits to a gap). The look
// is re-decided every fixation (0.25-0.5 s) and at once when the aim changes.
//
// The gaze leads (ErrorBudget::lead_s): a route point (a corner) that the drone will reach within
// lead_s is done with, and the eyes go on to the next one, into the next corridor, as pilots
// look ahead: in FPV drone racing the first fixation on a gate comes about 1.5 s before it
// (Pfeiffer and Scaramuzza, "Human-piloted drone racing: visual processing and control", RA-L
// 2021), and in turns pilots look at the inside of the future path. A ring or gate is looked at
// until it is passed (pilots move their gaze on about then: some 0.5 s after a hoop, Powell et
// al., Journal of Vision 2021).
//
// One error budget for both operators (ErrorBudget): the direction they give (the eye's point
// on the image, the sticks' direction) errs by a slowly wandering bias and a white jitter of the
// same size in degrees; both react after the same delay and follow through the same first-order
// lag; both give up on a ring or gate after the same time without progress. Their devices
// differ only where the body does: the eye jumps in a 40 ms saccade and blinks; the thumb
// holds its stick.
//
// The eye (gaze operator, a link::GazeSource at 120 Hz, Pupil Core's rate): the fixated world
// point projected into the FPV image from the true pose, followed through the lag (smooth
// pursuit), with the budget's direction error; a new look point is taken after the reaction
// delay and reached in a 40 ms saccade; blinks at about 15 a minute of 150 ms (confidence near
// 0, position garbage); glances (a fixation of 0.1-0.2 s some 10-20 degrees away, about every
// 8 s, never while a course element is near); a look point outside the image is looked at on the
// image's edge in its direction (the drone then turns towards it).
//
// The thumb (throttle, link::ThrottleSource at 50 Hz): the throttle that asks for the desired
// speed (the inverse of intent::desiredSpeed), pushed up over about a second, with small
// noise, released when the goal is reached.
//
// The RC pilot (link::SticksSource at 50 Hz): the direction to the same look point as stick
// deflections about the heading it sees (full deflection on the main axis), after the reaction
// delay, through the lag, with the budget's direction error (tan of the angle, in stick units on
// the minor axes); the thumbs start on the first look's deflection. The runtime holds the sticks'
// frame while a command holds (intent::RcFrameHold), as a pilot expects.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/intent/rc_intent.hpp"

namespace gpa::sim {

enum class OperatorKind { kGaze, kRc };
const char* toString(OperatorKind kind);
// "gaze" or "rc"; throws std::invalid_argument naming the value otherwise.
OperatorKind operatorKindFromString(const std::string& name);

// What both operators share (see the header comment). Angles are 1 sigma per axis.
struct ErrorBudget {
  double direction_bias_deg = 1.0;    // slowly wandering direction error (Ornstein-Uhlenbeck)
  double direction_bias_s = 0.8;      // ... its correlation time
  double direction_jitter_deg = 1.0;  // white direction error of each sample
  double reaction_s = 0.22;  // from a new look point to the eye's or thumb's move (the mean; the
                             // visual-motor latency Pfeiffer and Scaramuzza measured, 220 ms)
  double lag_s = 0.15;       // first-order lag of the eye's pursuit and of the thumb
  double lead_s = 1.5;       // a route point this near in time is done with: look at the next
  double give_up_s = 6.0;    // no progress this long towards a ring or gate: on to the next one
};
// Empty when valid, else what is wrong ("lag_s: must be positive").
std::string validate(const ErrorBudget& budget);

struct OperatorConfig {
  ErrorBudget budget;  // shared by both kinds
  // Course following.
  double reach_radius = 1.0;  // m: a route point within this is reached
  double pass_radius = 3.0;   // m: plane crossings farther from an element do not count
  // Looking.
  double look_distance = 6.0;      // m the fat probe must be free (or to the aim, if nearer)
  double probe_half_width = 0.35;  // m: the probe's outer rays, either side and above/below
  double search_step_deg = 2.0;    // yaw (and pitch) step of the free-direction search
  double search_max_yaw_deg = 60.0;
  double search_max_pitch_deg = 12.0;
  double look_height_band = 0.5;  // m: a look point stays this near the aim's height (the
                                  // operator flies through the forest, not over it)
  double fixation_min_s = 0.25, fixation_max_s = 0.5;  // between look decisions
  double stuck_after_s = 2.0;   // no progress (less than stuck_distance) this long with the
  double stuck_distance = 0.3;  // throttle up: that gap does not work, look for another one
  double avoid_deg = 10.0;      // ... away from the directions that did not work
  double avoid_for_s = 6.0;     // ... for this long
  // The eye.
  double gaze_rate = 120.0;  // Hz
  double saccade_duration_s = 0.04;
  double saccade_min_deg = 2.0;  // smaller look changes are followed without a saccade
  double blinks_per_minute = 15.0;
  double blink_duration_s = 0.15;
  double glance_interval_s = 8.0;  // mean, exponential
  double glance_min_s = 0.1, glance_max_s = 0.2;
  double glance_min_deg = 10.0, glance_max_deg = 20.0;
  double glance_quiet_distance = 4.0;  // m: no glance with a course element this near
  double edge_margin = 0.05;           // of the image size: where an off-image look point is put
  // The throttle.
  double desired_speed = 1.5;       // m/s asked for (gpa-eval: the task's or --desired-speed)
  intent::ThrottleConfig throttle;  // the mapping the runtime applies (to invert it)
  double throttle_rate = 50.0;      // Hz
  double throttle_ramp_s = 1.0;
  double throttle_noise = 0.005;  // 1 sigma, of the full range
  double start_time = 0.5;        // s: hands and eyes start here (the drone hovers before)
  // The RC pilot.
  double sticks_rate = 50.0;  // Hz
};
// Empty when valid, else what is wrong ("gaze_rate: must be positive").
std::string validate(const OperatorConfig& config);

// One thing the operator means to reach next.
struct Aim {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  int element = -1;    // course index (into Scenario::course) when the aim is a ring or a gate
  int primitive = -1;  // its world index
  bool goal = false;   // the task's goal (reached within its radius)
};

class CourseFollower {
 public:
  CourseFollower(const Scenario& scenario, const OperatorConfig& config);
  // The drone moved from a to b: advances past every aim that movement reached or passed.
  // Returns true when the current aim changed.
  bool update(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
  // Done with the current aim without reaching it (a corner the eyes have left for the next one,
  // a ring given up on). No effect when done().
  void skip();
  const std::vector<Aim>& aims() const { return aims_; }
  const Aim* current() const { return index_ < aims_.size() ? &aims_[index_] : nullptr; }
  std::size_t index() const { return index_; }
  bool done() const { return index_ >= aims_.size(); }
  // The course element the operator means to pass next (course index), -1 when none is left.
  int nextElement() const;

 private:
  bool reached(const Aim& aim, std::size_t i, const Eigen::Vector3d& a,
               const Eigen::Vector3d& b) const;

  const Scenario& scenario_;
  OperatorConfig config_;
  std::vector<Aim> aims_;
  std::size_t index_ = 0;
};

// The world point to look at from camera centre `eye` for `aim` (see the header comment);
// `previous` is the last look direction (unit), kept while it stays free and near the aim's.
// `avoid`: unit directions that did not work (the drone made no progress): candidates within
// avoid_deg of them are not taken.
Eigen::Vector3d chooseLook(const World& world, const Aim& aim, const Eigen::Vector3d& eye,
                           const std::optional<Eigen::Vector3d>& previous,
                           const OperatorConfig& config,
                           const std::vector<Eigen::Vector3d>& avoid = {});

// Both operators; one object serves the interfaces of its kind (gaze and throttle, or sticks and
// throttle). It observes the vehicle's true state at each poll.
class SimOperator {
 public:
  SimOperator(const Scenario& scenario, const link::Vehicle& vehicle,
              const geometry::CameraModel& fpv, OperatorKind kind, std::uint64_t seed,
              const OperatorConfig& config = {});
  SimOperator(const SimOperator&) = delete;
  SimOperator& operator=(const SimOperator&) = delete;

  OperatorKind kind() const { return kind_; }
  link::GazeSource& gaze() { return gaze_; }        // the gaze operator's eye
  link::SticksSource& sticks() { return sticks_; }  // the RC pilot's sticks
  link::ThrottleSource& throttle() { return throttle_; }

  const CourseFollower& follower() const { return follower_; }
  bool done() const { return follower_.done(); }
  std::optional<double> doneTime() const { return done_t_; }
  const std::optional<Eigen::Vector3d>& lookPoint() const { return look_; }
  int blinks() const { return blinks_; }
  int glances() const { return glances_; }
  int saccades() const { return saccades_; }
  int gapChanges() const { return gap_changes_; }  // looks given up for lack of progress
  int leads() const { return leads_; }             // corners left early for the next aim
  int givenUp() const { return given_up_; }        // rings and gates given up on

 private:
  struct Eye final : link::GazeSource {
    SimOperator* self = nullptr;
    std::vector<intent::GazeSample> poll(double now) override;
  };
  struct Thumb final : link::ThrottleSource {
    SimOperator* self = nullptr;
    std::optional<link::ThrottleSample> poll(double now) override;
  };
  struct Sticks final : link::SticksSource {
    SimOperator* self = nullptr;
    std::optional<intent::RcSticks> poll(double now) override;
  };

  void observe(double now);  // follows the vehicle and re-decides the look point when due
  geometry::Pose pose() const;
  Eigen::Vector3d eyePosition() const;
  Eigen::Vector2d pixelOf(const Eigen::Vector3d& world_point) const;  // clamped into the image
  intent::GazeSample eyeSample(double t);
  intent::RcSticks desiredSticks() const;
  double uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  double exponential(double mean) {
    return std::exponential_distribution<double>(1.0 / mean)(rng_);
  }

  const Scenario& scenario_;
  const link::Vehicle& vehicle_;
  geometry::CameraModel fpv_;
  OperatorKind kind_;
  OperatorConfig config_;
  CourseFollower follower_;
  std::mt19937_64 rng_;
  Eye gaze_;
  Thumb throttle_;
  Sticks sticks_;

  double observed_t_ = -1.0;
  Eigen::Vector3d last_position_ = Eigen::Vector3d::Zero();
  std::optional<double> done_t_;
  // Looking.
  std::optional<Eigen::Vector3d> look_;            // the world point the mind looks at now
  std::optional<Eigen::Vector3d> look_direction_;  // from the eye, when decided (for hysteresis)
  double next_decision_t_ = 0.0;
  // Progress: where the drone was when last seen to make headway, and the directions to avoid.
  Eigen::Vector3d progress_position_ = Eigen::Vector3d::Zero();
  double progress_t_ = 0.0;
  std::vector<std::pair<double, Eigen::Vector3d>> avoid_;  // (until, direction)
  int gap_changes_ = 0;
  double aim_progress_t_ = 0.0;  // the last headway towards the current aim (for give_up_s)
  int leads_ = 0, given_up_ = 0;
  // The eye: what it fixates (after the saccade latency), the saccade under way.
  std::optional<Eigen::Vector3d> fixated_;
  std::optional<Eigen::Vector3d> pending_;
  double pending_t_ = 0.0;
  Eigen::Vector2d saccade_from_ = Eigen::Vector2d::Zero();
  double saccade_t0_ = -1.0;
  double next_sample_t_ = 0.0;
  double next_blink_t_ = 0.0, blink_end_t_ = -1.0;
  double next_glance_t_ = 0.0, glance_end_t_ = -1.0;
  Eigen::Vector2d glance_offset_ = Eigen::Vector2d::Zero();  // px
  Eigen::Vector2d last_pixel_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d pursuit_px_ = Eigen::Vector2d::Zero();  // the eye, lagging its fixation point
  Eigen::Vector2d gaze_bias_ = Eigen::Vector2d::Zero();   // rad, per image axis
  double last_eye_t_ = -1.0;
  int blinks_ = 0, glances_ = 0, saccades_ = 0;
  // The thumb.
  double next_throttle_t_ = 0.0;
  // The RC pilot: desired deflections over time (for the reaction delay), the lagged output, the
  // wandering error.
  std::deque<std::pair<double, intent::RcSticks>> seen_;
  Eigen::Vector3d stick_ = Eigen::Vector3d::Zero();   // roll, pitch, climb
  Eigen::Vector3d wander_ = Eigen::Vector3d::Zero();  // the direction bias, in stick units
  double next_sticks_t_ = 0.0, last_sticks_t_ = 0.0;
};

}  // namespace gpa::sim
