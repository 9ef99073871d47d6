#include "hardware/sim/operators.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace gpa::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Vector3d elementCentre(const Primitive& p) {
  if (const Ring* r = std::get_if<Ring>(&p.shape)) return r->center;
  if (const Gate* g = std::get_if<Gate>(&p.shape)) return g->center;
  throw std::invalid_argument("course element " + p.id + " is neither a ring nor a gate");
}

double angleBetween(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// The free length (m, at most `length`) of the fat probe along unit `d` from `eye`: the centre ray
// and parallel rays half_width / 2 and half_width to either side and half_width above and below.
double freeLength(const World& world, const Eigen::Vector3d& eye, const Eigen::Vector3d& d,
                  double length, double half_width) {
  Eigen::Vector3d side = d.cross(Eigen::Vector3d::UnitZ());
  if (side.norm() < 1e-6) side = Eigen::Vector3d::UnitY();
  side.normalize();
  const Eigen::Vector3d up = side.cross(d).normalized();
  // Sideways the rays lie half_width / 2 apart: a tree 0.2 m thick cannot hide between two of them.
  const Eigen::Vector3d offsets[7] = {
      Eigen::Vector3d::Zero(),  half_width * side, -half_width * side, 0.5 * half_width * side,
      -0.5 * half_width * side, half_width * up,   -half_width * up};
  double free = length;
  for (const Eigen::Vector3d& o : offsets) {
    const RayHit h = world.raycast(eye + o, d, free);
    if (h.hit) free = std::min(free, h.range);
  }
  return free;
}

}  // namespace

const char* toString(OperatorKind kind) { return kind == OperatorKind::kGaze ? "gaze" : "rc"; }

OperatorKind operatorKindFromString(const std::string& name) {
  if (name == "gaze") return OperatorKind::kGaze;
  if (name == "rc") return OperatorKind::kRc;
  throw std::invalid_argument("unknown operator \"" + name + "\" (expected gaze or rc)");
}

std::string validate(const ErrorBudget& b) {
  struct Bound {
    double value;
    const char* name;
    bool positive;  // else only not negative
  };
  const Bound bounds[] = {
      {b.direction_bias_deg, "direction_bias_deg", false},
      {b.direction_bias_s, "direction_bias_s", true},
      {b.direction_jitter_deg, "direction_jitter_deg", false},
      {b.reaction_s, "reaction_s", false},
      {b.lag_s, "lag_s", true},
      {b.lead_s, "lead_s", false},
      {b.give_up_s, "give_up_s", true},
  };
  for (const Bound& p : bounds) {
    if (!std::isfinite(p.value) || p.value < 0.0 || (p.positive && p.value == 0.0))
      return std::string(p.name) + (p.positive ? ": must be positive" : ": must not be negative");
  }
  if (b.direction_bias_deg >= 45.0 || b.direction_jitter_deg >= 45.0)
    return "direction errors: must stay below 45 degrees";
  return {};
}

std::string validate(const OperatorConfig& c) {
  if (std::string e = validate(c.budget); !e.empty()) return "budget." + e;
  struct Positive {
    double value;
    const char* name;
  };
  const Positive positives[] = {
      {c.reach_radius, "reach_radius"},
      {c.pass_radius, "pass_radius"},
      {c.look_distance, "look_distance"},
      {c.probe_half_width, "probe_half_width"},
      {c.search_step_deg, "search_step_deg"},
      {c.fixation_min_s, "fixation_min_s"},
      {c.stuck_after_s, "stuck_after_s"},
      {c.stuck_distance, "stuck_distance"},
      {c.avoid_deg, "avoid_deg"},
      {c.avoid_for_s, "avoid_for_s"},
      {c.gaze_rate, "gaze_rate"},
      {c.saccade_duration_s, "saccade_duration_s"},
      {c.blink_duration_s, "blink_duration_s"},
      {c.glance_interval_s, "glance_interval_s"},
      {c.glance_min_s, "glance_min_s"},
      {c.throttle_rate, "throttle_rate"},
      {c.throttle_ramp_s, "throttle_ramp_s"},
      {c.sticks_rate, "sticks_rate"},
  };
  for (const Positive& p : positives) {
    if (!(std::isfinite(p.value) && p.value > 0.0))
      return std::string(p.name) + ": must be positive";
  }
  struct NonNegative {
    double value;
    const char* name;
  };
  const NonNegative non_negatives[] = {
      {c.search_max_yaw_deg, "search_max_yaw_deg"},
      {c.search_max_pitch_deg, "search_max_pitch_deg"},
      {c.look_height_band, "look_height_band"},
      {c.saccade_min_deg, "saccade_min_deg"},
      {c.blinks_per_minute, "blinks_per_minute"},
      {c.glance_min_deg, "glance_min_deg"},
      {c.glance_quiet_distance, "glance_quiet_distance"},
      {c.desired_speed, "desired_speed"},
      {c.throttle_noise, "throttle_noise"},
      {c.start_time, "start_time"},
  };
  for (const NonNegative& p : non_negatives) {
    if (!(std::isfinite(p.value) && p.value >= 0.0))
      return std::string(p.name) + ": must not be negative";
  }
  if (!(c.fixation_max_s >= c.fixation_min_s))
    return "fixation_max_s: must not be below fixation_min_s";
  if (!(c.glance_max_s >= c.glance_min_s)) return "glance_max_s: must not be below glance_min_s";
  if (!(c.glance_max_deg >= c.glance_min_deg))
    return "glance_max_deg: must not be below glance_min_deg";
  if (!(c.edge_margin >= 0.0 && c.edge_margin < 0.5)) return "edge_margin: must be in [0, 0.5)";
  if (std::string e = intent::validate(c.throttle); !e.empty()) return "throttle." + e;
  if (c.desired_speed > c.throttle.max_speed) {
    return "desired_speed: " + std::to_string(c.desired_speed) +
           " m/s is above the throttle's maximum of " + std::to_string(c.throttle.max_speed) +
           " m/s";
  }
  return {};
}

// ---------------------------------------------------------------------------------------------
// Course following

CourseFollower::CourseFollower(const Scenario& scenario, const OperatorConfig& config)
    : scenario_(scenario), config_(config) {
  const World& world = scenario.world;
  auto elementAim = [&](int k) {
    Aim a;
    a.element = k;
    a.primitive = scenario.course[static_cast<std::size_t>(k)];
    a.point = elementCentre(world.primitive(a.primitive));
    return a;
  };
  if (!scenario.task.route.empty()) {
    for (const Eigen::Vector3d& p : scenario.task.route) {
      if (aims_.empty() && (p - scenario.start.position).norm() <= config.reach_radius)
        continue;  // the start
      Aim a;
      a.point = p;
      for (int k = 0; k < static_cast<int>(scenario.course.size()); ++k) {
        if ((elementAim(k).point - p).norm() <= 0.5)
          a = elementAim(k);  // a route point at an opening
      }
      aims_.push_back(a);
    }
  } else {
    for (int k = 0; k < static_cast<int>(scenario.course.size()); ++k)
      aims_.push_back(elementAim(k));
  }
  if (const std::optional<Goal>& goal = scenario.task.goal) {
    if (!aims_.empty() && aims_.back().element < 0 &&
        (aims_.back().point - goal->position).norm() <= goal->radius) {
      aims_.back().goal = true;
      aims_.back().point = goal->position;
    } else {
      Aim a;
      a.point = goal->position;
      a.goal = true;
      aims_.push_back(a);
    }
  }
}

int CourseFollower::nextElement() const {
  for (std::size_t i = index_; i < aims_.size(); ++i) {
    if (aims_[i].element >= 0) return aims_[i].element;
  }
  return -1;
}

bool CourseFollower::reached(const Aim& aim, std::size_t i, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b) const {
  if (aim.element >= 0) {
    const Pass pass = scenario_.world.passes(aim.primitive, a, b);
    return pass.direction == 1 && (pass.point - aim.point).norm() <= config_.pass_radius;
  }
  if (aim.goal) return (b - aim.point).norm() <= scenario_.task.goal->radius;
  if ((b - aim.point).norm() <= config_.reach_radius) return true;
  // Passed it: crossed the plane through it normal to the leg that leads to it.
  const Eigen::Vector3d from = i == 0 ? scenario_.start.position : aims_[i - 1].point;
  const Eigen::Vector3d leg = aim.point - from;
  if (leg.norm() < 1e-9) return true;
  const Eigen::Vector3d n = leg.normalized();
  return n.dot(a - aim.point) < 0.0 && n.dot(b - aim.point) >= 0.0 &&
         (b - aim.point).norm() <= config_.pass_radius;
}

void CourseFollower::skip() {
  if (index_ < aims_.size()) ++index_;
}

bool CourseFollower::update(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  bool changed = false;
  while (index_ < aims_.size() && reached(aims_[index_], index_, a, b)) {
    ++index_;
    changed = true;
  }
  return changed;
}

// ---------------------------------------------------------------------------------------------
// Looking

Eigen::Vector3d chooseLook(const World& world, const Aim& aim, const Eigen::Vector3d& eye,
                           const std::optional<Eigen::Vector3d>& previous, const OperatorConfig& c,
                           const std::vector<Eigen::Vector3d>& avoid) {
  if (aim.element >= 0) return aim.point;  // the opening it means to take
  auto avoided = [&](const Eigen::Vector3d& d) {
    for (const Eigen::Vector3d& a : avoid) {
      if (angleBetween(a, d) < c.avoid_deg * kDeg) return true;
    }
    return false;
  };
  const Eigen::Vector3d to_aim = aim.point - eye;
  const double distance = to_aim.norm();
  if (distance < 1e-6) return aim.point;
  const Eigen::Vector3d d0 = to_aim / distance;
  const double length = std::min(distance, c.look_distance);
  // Candidate directions, nearest to the aim's first: yaw offsets at each pitch offset.
  struct Candidate {
    Eigen::Vector3d d;
    double angle;
    double free;
  };
  std::vector<Candidate> candidates;
  const double yaw0 = std::atan2(d0.y(), d0.x());
  const double pitch0 = std::asin(std::clamp(d0.z(), -1.0, 1.0));
  const int ny = static_cast<int>(c.search_max_yaw_deg / c.search_step_deg);
  const int np = static_cast<int>(c.search_max_pitch_deg / c.search_step_deg);
  for (int ip = -np; ip <= np; ++ip) {
    for (int iy = -ny; iy <= ny; ++iy) {
      const double yaw = yaw0 + iy * c.search_step_deg * kDeg,
                   pitch = pitch0 + ip * c.search_step_deg * kDeg;
      const Eigen::Vector3d d(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                              std::sin(pitch));
      if (ip != 0 && std::abs(eye.z() + length * d.z() - aim.point.z()) > c.look_height_band)
        continue;
      if (avoided(d)) continue;
      candidates.push_back({d, angleBetween(d, d0), 0.0});
    }
  }
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.angle < b.angle; });
  // Tiers of how free the probe must be: all the way, then three quarters, half, a quarter.
  const double prev_free =
      previous ? freeLength(world, eye, *previous, length, c.probe_half_width) : 0.0;
  const bool prev_near =
      previous && !avoided(*previous) && angleBetween(*previous, d0) <= c.search_max_yaw_deg * kDeg;
  const bool direct_ok = !avoided(d0);
  for (const double tier : {1.0, 0.75, 0.5, 0.25}) {
    const double need = tier * length - 1e-9;
    if (prev_near && prev_free >= need) {
      // Keep the committed gap unless the direct line is as free.
      if (direct_ok && freeLength(world, eye, d0, length, c.probe_half_width) >= need)
        return eye + d0 * length;
      return eye + *previous * length;
    }
    for (Candidate& cand : candidates) {
      if (cand.free == 0.0)
        cand.free = freeLength(world, eye, cand.d, length, c.probe_half_width) + 1e-12;
      if (cand.free >= need) return eye + cand.d * length;
    }
  }
  return eye + d0 * length;  // boxed in: look at the aim and let the planner hover or brake
}

// ---------------------------------------------------------------------------------------------
// The operator

SimOperator::SimOperator(const Scenario& scenario, const link::Vehicle& vehicle,
                         const geometry::CameraModel& fpv, OperatorKind kind, std::uint64_t seed,
                         const OperatorConfig& config)
    : scenario_(scenario),
      vehicle_(vehicle),
      fpv_(fpv),
      kind_(kind),
      config_(config),
      follower_(scenario, config),
      rng_(seed) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("operator config: " + e);
  gaze_.self = this;
  throttle_.self = this;
  sticks_.self = this;
  last_position_ = vehicle.state().position;
  next_sample_t_ = next_throttle_t_ = next_sticks_t_ = config.start_time;
  next_decision_t_ = config.start_time;
  next_blink_t_ =
      config.start_time +
      (config.blinks_per_minute > 0.0 ? exponential(60.0 / config.blinks_per_minute) : 1e18);
  next_glance_t_ = config.start_time + exponential(config.glance_interval_s);
}

geometry::Pose SimOperator::pose() const {
  const link::VehicleState s = vehicle_.state();
  geometry::Pose p;
  p.position = s.position;
  p.orientation = s.attitude;
  return p;
}

Eigen::Vector3d SimOperator::eyePosition() const {
  return (pose().worldFromBody() * fpv_.body_from_camera).translation();
}

void SimOperator::observe(double now) {
  if (now <= observed_t_) return;
  observed_t_ = now;
  const Eigen::Vector3d position = vehicle_.state().position;
  bool aim_changed = follower_.update(last_position_, position);
  last_position_ = position;
  if (follower_.done()) {
    if (!done_t_) done_t_ = now;
    return;
  }
  if (now < config_.start_time) return;
  const ErrorBudget& budget = config_.budget;
  // The gaze leads: a corner the drone will reach within lead_s is done with.
  if (const Aim* aim = follower_.current();
      aim->element < 0 && !aim->goal && follower_.index() + 1 < follower_.aims().size() &&
      (aim->point - position).norm() <= budget.lead_s * vehicle_.state().velocity.norm()) {
    follower_.skip();
    ++leads_;
    aim_changed = true;
  }
  // No headway for a while with the throttle up (ramped): that way does not work.
  bool stuck = false;
  if ((position - progress_position_).norm() >= config_.stuck_distance || aim_changed ||
      now < config_.start_time + config_.throttle_ramp_s) {
    progress_position_ = position;
    progress_t_ = now;
    aim_progress_t_ = now;
  } else if (now - progress_t_ > config_.stuck_after_s && look_direction_) {
    avoid_.emplace_back(now + config_.avoid_for_s, *look_direction_);
    progress_t_ = now;
    stuck = true;
    ++gap_changes_;
  }
  // No headway towards a ring or gate for give_up_s: a miss, on to the next aim.
  if (follower_.current()->element >= 0 && now - aim_progress_t_ > budget.give_up_s) {
    follower_.skip();
    ++given_up_;
    aim_changed = true;
    aim_progress_t_ = progress_t_ = now;
    progress_position_ = position;
    if (follower_.done()) {
      done_t_ = now;
      return;
    }
  }
  std::erase_if(avoid_, [&](const auto& a) { return a.first < now; });
  if (!aim_changed && !stuck && look_ && now < next_decision_t_) return;
  const Eigen::Vector3d eye = eyePosition();
  const std::optional<Eigen::Vector3d> previous =
      aim_changed || stuck ? std::nullopt : look_direction_;
  std::vector<Eigen::Vector3d> avoid;
  for (const auto& a : avoid_) avoid.push_back(a.second);
  const Eigen::Vector3d look =
      chooseLook(scenario_.world, *follower_.current(), eye, previous, config_, avoid);
  look_ = look;
  look_direction_ = (look - eye).normalized();
  next_decision_t_ = now + uniform(config_.fixation_min_s, config_.fixation_max_s);
  if (!fixated_) {
    fixated_ = look;  // the first look: already there when the eyes start
  } else if (angleBetween(*fixated_ - eye, look - eye) > config_.saccade_min_deg * kDeg) {
    if (!pending_ || aim_changed || stuck)
      pending_t_ = now + std::max(0.0, budget.reaction_s + uniform(-0.05, 0.05));
    pending_ = look;
  } else if (!pending_) {
    fixated_ = look;  // a small correction: followed smoothly
  }
}

Eigen::Vector2d SimOperator::pixelOf(const Eigen::Vector3d& world_point) const {
  const Eigen::Vector3d q =
      (pose().worldFromBody() * fpv_.body_from_camera).inverse() * world_point;
  const auto& in = fpv_.intrinsics;
  const Eigen::Vector2d centre(in.cx, in.cy);
  Eigen::Vector2d v;
  if (q.z() > 1e-6) {
    Eigen::Vector2d px;
    fpv_.project(q, px);
    v = px - centre;
  } else {
    v = Eigen::Vector2d(q.x(), q.y());  // behind: towards its side of the image, far out
    if (v.norm() < 1e-9) v = Eigen::Vector2d(1.0, 0.0);
    v *= 1e6 / v.norm();
  }
  const double hx = 0.5 * in.width * (1.0 - 2.0 * config_.edge_margin),
               hy = 0.5 * in.height * (1.0 - 2.0 * config_.edge_margin);
  const double s = std::min({1.0, std::abs(v.x()) > 0.0 ? hx / std::abs(v.x()) : 1.0,
                             std::abs(v.y()) > 0.0 ? hy / std::abs(v.y()) : 1.0});
  return centre + s * v;
}

intent::GazeSample SimOperator::eyeSample(double t) {
  const auto& in = fpv_.intrinsics;
  if (t >= next_blink_t_) {
    blink_end_t_ = t + config_.blink_duration_s;
    next_blink_t_ = blink_end_t_ + exponential(60.0 / config_.blinks_per_minute);
    ++blinks_;
  }
  if (t < blink_end_t_) {  // the pupil is lost: a low confidence and a position that means nothing
    return {t, Eigen::Vector2d(uniform(0.0, in.width), uniform(0.0, in.height)), uniform(0.0, 0.2)};
  }
  if (pending_ && t >= pending_t_) {
    saccade_from_ = last_pixel_;
    saccade_t0_ = t;
    fixated_ = pending_;
    pending_.reset();
    ++saccades_;
  }
  const ErrorBudget& budget = config_.budget;
  const double dt = last_eye_t_ < 0.0 ? 0.0 : t - last_eye_t_;
  const Eigen::Vector2d target = pixelOf(*fixated_);
  const bool in_saccade = saccade_t0_ >= 0.0 && t - saccade_t0_ < config_.saccade_duration_s;
  if (in_saccade) {
    pursuit_px_ =
        saccade_from_ + (t - saccade_t0_) / config_.saccade_duration_s * (target - saccade_from_);
  } else if (last_eye_t_ < 0.0 ||
             (saccade_t0_ >= 0.0 && last_eye_t_ - saccade_t0_ < config_.saccade_duration_s)) {
    pursuit_px_ = target;  // the first sample, or a saccade just landed: the eye is on it
  } else {
    pursuit_px_ += (target - pursuit_px_) * (1.0 - std::exp(-dt / budget.lag_s));
    // Pursuit falls behind: a catch-up saccade (de Brouwer et al., J. Neurophysiol. 2002).
    if ((target - pursuit_px_).norm() >
        fpv_.intrinsics.fx * std::tan(config_.saccade_min_deg * kDeg)) {
      saccade_from_ = pursuit_px_;
      saccade_t0_ = t;
      ++saccades_;
    }
  }
  last_eye_t_ = t;
  Eigen::Vector2d px = pursuit_px_;
  if (!in_saccade && t >= next_glance_t_) {
    const Aim* aim = follower_.current();
    const bool quiet =
        aim && aim->element >= 0 &&
        (aim->point - vehicle_.state().position).norm() < config_.glance_quiet_distance;
    if (quiet) {
      next_glance_t_ = t + 1.0;  // not now: a course element is near
    } else {
      glance_end_t_ = t + uniform(config_.glance_min_s, config_.glance_max_s);
      next_glance_t_ = glance_end_t_ + exponential(config_.glance_interval_s);
      const double angle = uniform(0.0, 2.0 * std::numbers::pi);
      const double size =
          in.fx * std::tan(uniform(config_.glance_min_deg, config_.glance_max_deg) * kDeg);
      glance_offset_ = size * Eigen::Vector2d(std::cos(angle), std::sin(angle));
      ++glances_;
    }
  }
  if (!in_saccade && t < glance_end_t_) {
    const Eigen::Vector2d g = px + glance_offset_;
    px = Eigen::Vector2d(std::clamp(g.x(), 0.0, in.width - 1.0),
                         std::clamp(g.y(), 0.0, in.height - 1.0));
  }
  last_pixel_ = px;
  // The budget's direction error: the wandering bias (Ornstein-Uhlenbeck, exact discretisation)
  // and the jitter, as angles at the camera.
  std::normal_distribution<double> unit(0.0, 1.0);
  const double a = std::exp(-dt / budget.direction_bias_s);
  const double jitter = budget.direction_jitter_deg * kDeg;
  for (int k = 0; k < 2; ++k) {
    gaze_bias_[k] =
        a * gaze_bias_[k] + budget.direction_bias_deg * kDeg * std::sqrt(1.0 - a * a) * unit(rng_);
  }
  const Eigen::Vector2d error(gaze_bias_.x() + jitter * unit(rng_),
                              gaze_bias_.y() + jitter * unit(rng_));
  const Eigen::Vector2d noisy(px.x() + in.fx * std::tan(error.x()),
                              px.y() + in.fy * std::tan(error.y()));
  return {t, noisy, uniform(0.85, 1.0)};
}

std::vector<intent::GazeSample> SimOperator::Eye::poll(double now) {
  SimOperator& o = *self;
  o.observe(now);
  std::vector<intent::GazeSample> out;
  if (o.done() || !o.fixated_) return out;  // the course is flown: the eyes leave the screen
  while (o.next_sample_t_ <= now + 1e-9) {
    out.push_back(o.eyeSample(o.next_sample_t_));
    o.next_sample_t_ += 1.0 / o.config_.gaze_rate;
  }
  return out;
}

std::optional<link::ThrottleSample> SimOperator::Thumb::poll(double now) {
  SimOperator& o = *self;
  o.observe(now);
  if (o.next_throttle_t_ > now + 1e-9) return std::nullopt;
  double t = o.next_throttle_t_;
  while (o.next_throttle_t_ <= now + 1e-9) {
    t = o.next_throttle_t_;
    o.next_throttle_t_ += 1.0 / o.config_.throttle_rate;
  }
  const intent::ThrottleConfig& tc = o.config_.throttle;
  double value = 0.0;
  if (!o.done() && o.config_.desired_speed > 0.0) {
    const double full = tc.deadzone + o.config_.desired_speed / tc.max_speed * (1.0 - tc.deadzone);
    const double ramp =
        std::clamp((t - o.config_.start_time) / o.config_.throttle_ramp_s, 0.0, 1.0);
    value = full * ramp + std::normal_distribution<double>(0.0, o.config_.throttle_noise)(o.rng_);
  }
  return link::ThrottleSample{t, std::clamp(value, 0.0, 1.0)};
}

intent::RcSticks SimOperator::desiredSticks() const {
  if (done() || !look_) return {};
  const geometry::Pose p = pose();
  Eigen::Vector3d forward = p.orientation * Eigen::Vector3d::UnitX();
  forward.z() = 0.0;
  if (forward.norm() < 1e-6) return {};
  forward.normalize();
  const Eigen::Vector3d right(forward.y(), -forward.x(), 0.0);
  const Eigen::Vector3d d = *look_ - p.position;
  Eigen::Vector3d s(d.dot(right), d.dot(forward), d.z());  // roll, pitch, climb
  // A pilot climbs and sinks gently: the vertical command stays within half the horizontal one
  // (about 27 degrees), unless there is nothing horizontal to do.
  const double horizontal = std::max(std::abs(s.x()), std::abs(s.y()));
  if (horizontal > 1e-3) s.z() = std::clamp(s.z(), -0.5 * horizontal, 0.5 * horizontal);
  const double m = s.cwiseAbs().maxCoeff();
  if (m < 1e-9) return {};
  s /=
      m;  // full deflection on the main axis: the sticks give the direction, the throttle the speed
  return {s.x(), s.y(), s.z()};
}

std::optional<intent::RcSticks> SimOperator::Sticks::poll(double now) {
  SimOperator& o = *self;
  o.observe(now);
  if (o.next_sticks_t_ > now + 1e-9) return std::nullopt;
  const OperatorConfig& c = o.config_;
  const ErrorBudget& b = c.budget;
  while (o.next_sticks_t_ <= now + 1e-9) {
    const double t = o.next_sticks_t_;
    const double dt = std::max(0.0, t - o.last_sticks_t_);
    o.last_sticks_t_ = t;
    o.next_sticks_t_ += 1.0 / c.sticks_rate;
    const bool first = o.seen_.empty();
    o.seen_.emplace_back(t, o.desiredSticks());
    if (first) {  // the thumbs are in place before the throttle goes up: no lag from centre
      const intent::RcSticks& d = o.seen_.back().second;
      o.stick_ = Eigen::Vector3d(d.roll, d.pitch, d.climb);
    }
    // The reaction delay: the thumb acts on what the eyes saw reaction_s ago.
    while (o.seen_.size() > 1 && o.seen_[1].first <= t - b.reaction_s) o.seen_.pop_front();
    const intent::RcSticks& target =
        o.seen_.front().second;  // the oldest kept: reaction_s ago (or the first)
    const Eigen::Vector3d goal(target.roll, target.pitch, target.climb);
    o.stick_ += (goal - o.stick_) * (1.0 - std::exp(-dt / b.lag_s));
    // The direction bias: on a fully deflected main axis, a deflection of tan(angle) on another
    // turns the direction by that angle.
    std::normal_distribution<double> unit(0.0, 1.0);
    const double bias = std::tan(b.direction_bias_deg * kDeg);
    for (int k = 0; k < 3; ++k) {  // Ornstein-Uhlenbeck, exact discretisation
      const double a = std::exp(-dt / b.direction_bias_s);
      o.wander_[k] = a * o.wander_[k] + bias * std::sqrt(1.0 - a * a) * unit(o.rng_);
    }
  }
  if (o.done()) return intent::RcSticks{};  // hands off: centred sticks
  std::normal_distribution<double> jitter(0.0, std::tan(b.direction_jitter_deg * kDeg));
  Eigen::Vector3d out = o.stick_ + o.wander_;
  for (int k = 0; k < 3; ++k) out[k] = std::clamp(out[k] + jitter(o.rng_), -1.0, 1.0);
  return intent::RcSticks{out.x(), out.y(), out.z()};
}

}  // namespace gpa::sim
