#include "hardware/mavlink/mavlink_vehicle.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace gpa::mavlink {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

const char* resultName(int result) {
  switch (result) {
    case mav::kResultAccepted:
      return "accepted";
    case mav::kResultTemporarilyRejected:
      return "temporarily rejected";
    case mav::kResultDenied:
      return "denied";
    case mav::kResultUnsupported:
      return "unsupported";
    case mav::kResultFailed:
      return "failed";
    case mav::kResultInProgress:
      return "in progress";
    default:
      return "refused";
  }
}

// PX4's custom_mode: {u16 reserved, u8 main_mode, u8 sub_mode} (px4_custom_mode.h).
std::string px4ModeName(std::uint32_t custom_mode) {
  const unsigned main = (custom_mode >> 16) & 0xFF, sub = (custom_mode >> 24) & 0xFF;
  static const char* const kMain[] = {"",     "MANUAL",   "ALTCTL",     "POSCTL",   "AUTO",
                                      "ACRO", "OFFBOARD", "STABILIZED", "RATTITUDE"};
  static const char* const kAuto[] = {"",    "READY", "TAKEOFF", "LOITER",        "MISSION",
                                      "RTL", "LAND",  "RTGS",    "FOLLOW_TARGET", "PRECLAND"};
  if (main == 4 && sub >= 1 && sub < std::size(kAuto)) return std::string("AUTO.") + kAuto[sub];
  if (main >= 1 && main < std::size(kMain)) return kMain[main];
  return "mode " + std::to_string(custom_mode);
}

std::string copterModeName(std::uint32_t custom_mode) {
  switch (custom_mode) {
    case 0:
      return "STABILIZE";
    case 1:
      return "ACRO";
    case 2:
      return "ALT_HOLD";
    case 3:
      return "AUTO";
    case 4:
      return "GUIDED";
    case 5:
      return "LOITER";
    case 6:
      return "RTL";
    case 7:
      return "CIRCLE";
    case 9:
      return "LAND";
    case 16:
      return "POSHOLD";
    case 17:
      return "BRAKE";
    default:
      return "mode " + std::to_string(custom_mode);
  }
}

}  // namespace

std::string validate(const Geofence& fence) {
  if (!fence.min.allFinite() || !fence.max.allFinite()) return "geofence: must be finite";
  if ((fence.max.array() <= fence.min.array()).any()) return "geofence: max must exceed min";
  return "";
}

link::TrajectorySetpoint applyGeofence(const Geofence& fence, const link::TrajectorySetpoint& s,
                                       bool* clamped) {
  link::TrajectorySetpoint out = s;
  bool any = false;
  for (int i = 0; i < 3; ++i) {
    const bool below = s.position[i]<fence.min[i], above = s.position[i]> fence.max[i];
    if (!below && !above) continue;
    any = true;
    out.position[i] = below ? fence.min[i] : fence.max[i];
    // Nothing may push further out of the box.
    if ((below && out.velocity[i] < 0) || (above && out.velocity[i] > 0)) out.velocity[i] = 0;
    if ((below && out.acceleration[i] < 0) || (above && out.acceleration[i] > 0))
      out.acceleration[i] = 0;
    out.jerk[i] = 0;
  }
  if (clamped) *clamped = any;
  return out;
}

std::string validate(const MavlinkVehicleConfig& c) {
  if (!c.frames.origin.allFinite() || !std::isfinite(c.frames.north_yaw))
    return "frames: must be finite";
  if (c.fence)
    if (std::string e = validate(*c.fence); !e.empty()) return e;
  auto rate = [](double r) { return std::isfinite(r) && r > 0.0 && r <= 1000.0; };
  if (!rate(c.setpoint_rate)) return "setpoint_rate: must be in (0, 1000] Hz";
  if (c.setpoint_rate < 20.0) return "setpoint_rate: at least 20 Hz (PX4 needs a steady stream)";
  if (!rate(c.heartbeat_rate)) return "heartbeat_rate: must be in (0, 1000] Hz";
  if (!(c.telemetry_timeout_s > 0.0 && std::isfinite(c.telemetry_timeout_s)))
    return "telemetry_timeout_s: must be positive";
  if (!(c.hold_after_s > 0.0 && std::isfinite(c.hold_after_s)))
    return "hold_after_s: must be positive";
  if (!(c.command_timeout_s > 0.0 && std::isfinite(c.command_timeout_s)))
    return "command_timeout_s: must be positive";
  if (c.command_attempts < 1) return "command_attempts: at least 1";
  if (c.require_signing && !c.signing_key) return "require_signing: needs a signing key";
  if (c.throttle_channel < 0 || c.throttle_channel > 18) return "throttle_channel: 0..18";
  if (!(c.throttle_pwm_max > c.throttle_pwm_min)) return "throttle_pwm_max: must exceed the min";
  return "";
}

const char* toString(Autopilot autopilot) {
  switch (autopilot) {
    case Autopilot::kPx4:
      return "PX4";
    case Autopilot::kArduPilot:
      return "ArduPilot";
    case Autopilot::kGeneric:
      return "generic";
    case Autopilot::kUnknown:
      break;
  }
  return "unknown";
}

std::string modeName(Autopilot autopilot, std::uint32_t custom_mode) {
  if (autopilot == Autopilot::kArduPilot) return copterModeName(custom_mode);
  return px4ModeName(custom_mode);
}

bool isSteeringMode(Autopilot autopilot, std::uint32_t custom_mode) {
  if (autopilot == Autopilot::kArduPilot) return custom_mode == 4;
  return ((custom_mode >> 16) & 0xFF) == 6;
}

// ---- The radio's throttle

class RcThrottleSource final : public link::ThrottleSource {
 public:
  explicit RcThrottleSource(MavlinkVehicle& vehicle) : vehicle_(vehicle) {}
  std::optional<link::ThrottleSample> poll(double) override {
    std::lock_guard lock(vehicle_.mutex_);
    if (!vehicle_.throttle_ || vehicle_.throttle_->t <= last_) return std::nullopt;
    last_ = vehicle_.throttle_->t;
    return vehicle_.throttle_;
  }

 private:
  MavlinkVehicle& vehicle_;
  double last_ = -std::numeric_limits<double>::infinity();
};

// ---- MavlinkVehicle

MavlinkVehicle::MavlinkVehicle(const MavlinkVehicleConfig& config,
                               std::unique_ptr<Transport> transport, Clock clock)
    : config_(config), transport_(std::move(transport)), clock_(std::move(clock)) {
  if (const std::string e = validate(config); !e.empty()) throw std::invalid_argument(e);
  if (!transport_) throw std::invalid_argument("transport: none");
  if (!clock_) throw std::invalid_argument("clock: none");
  local_port_ = transport_->localPort();
  if (config.signing_key) {
    signer_.emplace(*config.signing_key, config.signing_link_id);
    verifier_.emplace(*config.signing_key, config.require_signing);
  }
  state_.position = nedToWorldPoint(config.frames, Eigen::Vector3d::Zero());
  state_.armed = false;
  thread_ = std::thread([this] { run(); });
}

MavlinkVehicle::~MavlinkVehicle() {
  quit_ = true;
  ack_cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

double MavlinkVehicle::steadyNow() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
}

link::VehicleState MavlinkVehicle::state() const {
  std::lock_guard lock(mutex_);
  link::VehicleState s = state_;
  s.armed = armed_;
  return s;
}

void MavlinkVehicle::command(const link::TrajectorySetpoint& setpoint) {
  if (const std::string e = link::validate(setpoint); !e.empty())
    throw std::invalid_argument("setpoint." + e);
  std::lock_guard lock(mutex_);
  setpoint_ = setpoint;
  setpoint_at_ = steadyNow();
  hold_.reset();
}

bool MavlinkVehicle::steering() const {
  std::lock_guard lock(mutex_);
  return armed_ && have_mode_ && isSteeringMode(autopilot_, custom_mode_) && !link_lost_;
}

bool MavlinkVehicle::hasTelemetry() const {
  std::lock_guard lock(mutex_);
  return has_position_;
}

FlightControllerStatus MavlinkVehicle::status() const {
  const double now = steadyNow();
  FlightControllerStatus s;
  s.transport = transport_->describe();  // the transport's own state: read-only, benign
  std::lock_guard lock(mutex_);
  s.heartbeat_age_s = heartbeat_at_ < 0 ? -1.0 : now - heartbeat_at_;
  s.telemetry_age_s = position_at_ < 0 ? -1.0 : now - position_at_;
  s.connected = heartbeat_at_ >= 0 && s.heartbeat_age_s < 3.0 / config_.heartbeat_rate + 0.5;
  s.autopilot = autopilot_;
  s.target_system = target_system_;
  s.target_component = target_component_;
  s.link_lost = link_lost_;
  s.armed = armed_;
  s.mode = have_mode_ ? modeName(autopilot_, custom_mode_) : "";
  s.in_our_mode = have_mode_ && isSteeringMode(autopilot_, custom_mode_);
  s.steering = armed_ && s.in_our_mode && !link_lost_;
  s.landed_state = landed_state_;
  s.battery_v = battery_v_;
  s.battery_percent = battery_percent_;
  s.setpoint_rate_hz = static_cast<double>(std::count_if(
      setpoint_times_.begin(), setpoint_times_.end(), [&](double t) { return t > now - 1.0; }));
  s.setpoints_sent = setpoints_sent_;
  s.frames_in = frames_in_;
  s.frames_out = frames_out_;
  s.signature_refused = signature_refused_;
  s.fence_clamps = fence_clamps_;
  s.parser = parser_.counters();
  s.texts.assign(texts_.begin(), texts_.end());
  return s;
}

std::vector<FlightControllerEvent> MavlinkVehicle::takeEvents() {
  std::lock_guard lock(mutex_);
  std::vector<FlightControllerEvent> out(events_.begin(), events_.end());
  events_.clear();
  return out;
}

std::unique_ptr<link::ThrottleSource> MavlinkVehicle::throttleSource() {
  if (config_.throttle_channel == 0) return nullptr;
  return std::make_unique<RcThrottleSource>(*this);
}

void MavlinkVehicle::pushEvent(double t, std::string kind, std::string message) {
  events_.push_back({t, std::move(kind), std::move(message)});
  while (events_.size() > 200) events_.pop_front();
}

// ---- The pilot's commands

CommandOutcome MavlinkVehicle::sendCommand(CommandLong command, const char* what) {
  std::lock_guard one_at_a_time(command_mutex_);
  std::unique_lock lock(mutex_);
  if (target_system_ == 0)
    return {false, -1, std::string(what) + ": no flight controller heard yet"};
  command.target_system = static_cast<std::uint8_t>(target_system_);
  command.target_component = static_cast<std::uint8_t>(target_component_);
  for (int attempt = 0; attempt < config_.command_attempts && !quit_; ++attempt) {
    command.confirmation = static_cast<std::uint8_t>(attempt);
    outgoing_ = command;
    outgoing_due_ = true;
    ack_.reset();
    auto deadline = std::chrono::steady_clock::now() +
                    std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(config_.command_timeout_s));
    for (;;) {
      const bool got = ack_cv_.wait_until(lock, deadline, [&] { return quit_ || ack_; });
      if (!got || quit_) break;
      if (ack_->result == mav::kResultInProgress) {  // wait it out, with a fresh timeout
        ack_.reset();
        deadline = std::chrono::steady_clock::now() +
                   std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                       std::chrono::duration<double>(config_.command_timeout_s));
        continue;
      }
      const int result = ack_->result;
      outgoing_.reset();
      ack_.reset();
      std::string message = std::string(what) + ": " + resultName(result);
      if (result != mav::kResultAccepted) message += " (MAV_RESULT " + std::to_string(result) + ")";
      pushEvent(clock_(), "command", message);
      return {result == mav::kResultAccepted, result, message};
    }
  }
  outgoing_.reset();
  outgoing_due_ = false;
  std::string message = std::string(what) + ": no COMMAND_ACK in " +
                        std::to_string(config_.command_attempts) + " attempts";
  pushEvent(clock_(), "command", message);
  return {false, -1, message};
}

CommandOutcome MavlinkVehicle::arm() {
  CommandLong c;
  c.command = mav::kCmdComponentArmDisarm;
  c.param1 = 1;
  return sendCommand(c, "arm");
}

CommandOutcome MavlinkVehicle::disarm() {
  CommandLong c;
  c.command = mav::kCmdComponentArmDisarm;
  c.param1 = 0;
  return sendCommand(c, "disarm");
}

CommandOutcome MavlinkVehicle::engage() {
  Autopilot autopilot;
  bool streaming;
  {
    std::lock_guard lock(mutex_);
    autopilot = autopilot_;
    const double now = steadyNow();
    const auto recent = std::count_if(setpoint_times_.begin(), setpoint_times_.end(),
                                      [&](double t) { return t > now - 0.5; });
    streaming = !setpoint_times_.empty() && setpoint_times_.front() <= now - 0.5 && recent >= 5;
  }
  const char* what = autopilot == Autopilot::kArduPilot ? "guided" : "offboard";
  // PX4 refuses OFFBOARD without a stream of setpoints (> 2 Hz) already flowing.
  if (!streaming)
    return {false, -1,
            std::string(what) +
                ": no setpoint stream of 10 Hz or more for the last 0.5 s (no "
                "telemetry yet, or the link is down)"};
  CommandLong c;
  c.command = mav::kCmdDoSetMode;
  c.param1 = mav::kModeFlagCustomModeEnabled;
  c.param2 = autopilot == Autopilot::kArduPilot ? 4.0f : 6.0f;  // GUIDED; PX4 main mode OFFBOARD
  return sendCommand(c, what);
}

CommandOutcome MavlinkVehicle::hold() {
  Autopilot autopilot;
  {
    std::lock_guard lock(mutex_);
    autopilot = autopilot_;
  }
  CommandLong c;
  c.command = mav::kCmdDoSetMode;
  c.param1 = mav::kModeFlagCustomModeEnabled;
  if (autopilot == Autopilot::kArduPilot) {
    c.param2 = 5.0f;  // LOITER
  } else {
    c.param2 = 4.0f;  // AUTO
    c.param3 = 3.0f;  // LOITER
  }
  return sendCommand(c, "hold");
}

CommandOutcome MavlinkVehicle::land() {
  CommandLong c;
  c.command = mav::kCmdNavLand;
  c.param5 = c.param6 = c.param7 = std::numeric_limits<float>::quiet_NaN();  // here
  return sendCommand(c, "land");
}

// ---- The link's thread

void MavlinkVehicle::sendMessage(const Message& m) {
  FrameHeader header;
  header.seq = seq_++;
  header.sysid = config_.system_id;
  header.compid = config_.component_id;
  const std::vector<std::uint8_t> bytes = encodeOutgoing(signer_, m, header);
  if (transport_->send(bytes)) {
    std::lock_guard lock(mutex_);
    ++frames_out_;
  }
}

void MavlinkVehicle::sendSetpoint(double now) {
  link::TrajectorySetpoint s;
  int target_system, target_component;
  {
    std::lock_guard lock(mutex_);
    const bool quiet = !setpoint_ || now - setpoint_at_ > config_.hold_after_s;
    // Outside our mode somebody else flies it: the hold follows the vehicle, so that engaging our
    // mode again holds where it is then, not where it was.
    const bool ours = have_mode_ && isSteeringMode(autopilot_, custom_mode_);
    if (quiet && (!hold_ || !ours)) {
      if (!has_position_) return;  // nothing to hold yet: no stream before the first telemetry
      link::TrajectorySetpoint h;
      h.position = state_.position;
      h.yaw = yawOf(state_.attitude);
      hold_ = h;
    }
    s = quiet ? *hold_ : *setpoint_;
    target_system = target_system_;
    target_component = target_component_;
    if (config_.fence) {
      bool clamped = false;
      s = applyGeofence(*config_.fence, s, &clamped);
      if (clamped && fence_clamps_++ % 50 == 0)
        pushEvent(clock_(), "fence", "a setpoint outside the geofence was clamped into it");
    }
  }
  SetPositionTargetLocalNed m = toSetpointMessage(config_.frames, s);
  m.time_boot_ms = static_cast<std::uint32_t>(std::llround(now * 1e3));
  m.target_system = static_cast<std::uint8_t>(target_system);
  m.target_component = static_cast<std::uint8_t>(target_component);
  const std::uint64_t before = frames_out_;
  sendMessage(m);
  std::lock_guard lock(mutex_);
  if (frames_out_ != before) {
    ++setpoints_sent_;
    setpoint_times_.push_back(now);
    while (!setpoint_times_.empty() && setpoint_times_.front() < now - 2.0)
      setpoint_times_.pop_front();
  }
}

void MavlinkVehicle::checkLink(double now) {
  std::lock_guard lock(mutex_);
  const bool fresh = position_at_ >= 0 && now - position_at_ <= config_.telemetry_timeout_s;
  if (fresh && link_lost_) {
    link_lost_ = false;
    pushEvent(clock_(), "link",
              link_seen_ ? "telemetry is back: the link is up again"
                         : "telemetry from the flight controller (" + transport_->describe() + ")");
    link_seen_ = true;
  } else if (!fresh && !link_lost_) {
    link_lost_ = true;
    std::ostringstream out;
    out << "LINK LOST: no telemetry for " << config_.telemetry_timeout_s << " s";
    pushEvent(clock_(), "link", out.str());
  }
  if (setpoint_times_.size() > 0 && setpoint_times_.front() < now - 2.0)
    setpoint_times_.pop_front();
}

void MavlinkVehicle::handle(const Frame& frame, double now) {
  if (verifier_) {
    if (const std::string why = verifier_->verify(frame); !why.empty()) {
      std::lock_guard lock(mutex_);
      if (signature_refused_++ % 100 == 0) pushEvent(clock_(), "link", "frame refused: " + why);
      return;
    }
  }
  Message message;
  try {
    message = decodePayload(frame.msgid, frame.payload);
  } catch (const DecodeError&) {
    return;  // counted by nobody: the parser checked its length and checksum, so this is rare
  }
  std::lock_guard lock(mutex_);
  ++frames_in_;
  if (const auto* hb = std::get_if<Heartbeat>(&message)) {
    if (hb->autopilot == mav::kAutopilotInvalid || hb->type == mav::kTypeGcs) return;
    if (target_system_ == 0) {
      target_system_ = frame.sysid;
      target_component_ = frame.compid;
    }
    if (frame.sysid != target_system_ || frame.compid != target_component_) return;
    heartbeat_at_ = now;
    autopilot_ = hb->autopilot == mav::kAutopilotPx4             ? Autopilot::kPx4
                 : hb->autopilot == mav::kAutopilotArdupilotMega ? Autopilot::kArduPilot
                                                                 : Autopilot::kGeneric;
    const bool armed = (hb->base_mode & mav::kModeFlagSafetyArmed) != 0;
    const double t = clock_();
    if (armed != armed_) pushEvent(t, "armed", armed ? "armed" : "disarmed");
    armed_ = armed;
    if (!have_mode_ || hb->custom_mode != custom_mode_) {
      const bool was_ours = have_mode_ && isSteeringMode(autopilot_, custom_mode_);
      const bool ours = isSteeringMode(autopilot_, hb->custom_mode);
      const std::string name = modeName(autopilot_, hb->custom_mode);
      if (was_ours && !ours) {
        pushEvent(t, "mode",
                  "the flight controller left " + modeName(autopilot_, custom_mode_) + " for " +
                      name + ": the planner no longer steers");
      } else {
        pushEvent(t, "mode", "mode " + name + (ours ? ": the planner steers" : ""));
      }
      custom_mode_ = hb->custom_mode;
      have_mode_ = true;
    }
    return;
  }
  if (target_system_ != 0 && frame.sysid != target_system_) return;  // another vehicle's
  const FrameConvention& c = config_.frames;
  if (const auto* p = std::get_if<LocalPositionNed>(&message)) {
    const Eigen::Vector3d pos = nedToWorldPoint(c, {p->x, p->y, p->z});
    const Eigen::Vector3d vel = nedToWorldVector(c, {p->vx, p->vy, p->vz});
    if (!finite(pos) || !finite(vel)) return;
    state_.position = pos;
    state_.velocity = vel;
    state_.t = clock_();
    position_at_ = now;
    has_position_ = true;
  } else if (const auto* o = std::get_if<Odometry>(&message)) {
    if (o->frame_id != mav::kFrameLocalNed) return;  // only local NED positions are ours
    const Eigen::Quaterniond q_nf(o->q[0], o->q[1], o->q[2], o->q[3]);
    if (!std::isfinite(q_nf.norm()) || q_nf.norm() < 0.5) return;
    const Eigen::Quaterniond q_wb = nedFrdToWorldFlu(c, q_nf);
    const Eigen::Vector3d pos = nedToWorldPoint(c, {o->x, o->y, o->z});
    const Eigen::Vector3d v(o->vx, o->vy, o->vz);
    const Eigen::Vector3d vel = o->child_frame_id == 12  // MAV_FRAME_BODY_FRD
                                    ? Eigen::Vector3d(q_wb * frdToFlu(v))
                                    : nedToWorldVector(c, v);
    const Eigen::Vector3d rates = frdToFlu({o->rollspeed, o->pitchspeed, o->yawspeed});
    if (!finite(pos) || !finite(vel) || !finite(rates)) return;
    state_.position = pos;
    state_.velocity = vel;
    state_.attitude = q_wb;
    state_.angular_velocity = rates;
    state_.t = clock_();
    position_at_ = now;
    has_position_ = true;
  } else if (const auto* a = std::get_if<AttitudeQuaternion>(&message)) {
    const Eigen::Quaterniond q_nf(a->q1, a->q2, a->q3, a->q4);
    const Eigen::Vector3d rates = frdToFlu({a->rollspeed, a->pitchspeed, a->yawspeed});
    if (!std::isfinite(q_nf.norm()) || q_nf.norm() < 0.5 || !finite(rates)) return;
    state_.attitude = nedFrdToWorldFlu(c, q_nf);
    state_.angular_velocity = rates;
  } else if (const auto* st = std::get_if<SysStatus>(&message)) {
    battery_v_ = st->voltage_battery == 0xFFFF ? -1.0 : st->voltage_battery * 1e-3;
    battery_percent_ = st->battery_remaining;
  } else if (const auto* text = std::get_if<StatusText>(&message)) {
    const double t = clock_();
    texts_.push_back({t, text->severity, text->text});
    while (texts_.size() > 20) texts_.pop_front();
    if (text->severity <= mav::kSeverityWarning)
      pushEvent(t, "text", toString(autopilot_) + std::string(": ") + text->text);
  } else if (const auto* ext = std::get_if<ExtendedSysState>(&message)) {
    landed_state_ = ext->landed_state;
  } else if (const auto* rc = std::get_if<RcChannels>(&message)) {
    const int ch = config_.throttle_channel;
    if (ch < 1 || ch > rc->chancount) return;
    const std::uint16_t pwm = rc->chan[static_cast<std::size_t>(ch - 1)];
    if (pwm == 0 || pwm == 0xFFFF) return;  // unused or no signal
    const double v =
        (pwm - config_.throttle_pwm_min) / (config_.throttle_pwm_max - config_.throttle_pwm_min);
    throttle_ = link::ThrottleSample{clock_(), std::clamp(v, 0.0, 1.0)};
  } else if (const auto* ack = std::get_if<CommandAck>(&message)) {
    if (outgoing_ && ack->command == outgoing_->command) {
      ack_ = *ack;
      ack_cv_.notify_all();
    }
  }
}

void MavlinkVehicle::run() {
  const double setpoint_period = 1.0 / config_.setpoint_rate;
  const double heartbeat_period = 1.0 / config_.heartbeat_rate;
  double next_setpoint = steadyNow(), next_heartbeat = steadyNow();
  double transport_error_at = -1e9;
  while (!quit_) {
    double now = steadyNow();
    const double wait = std::clamp(std::min(next_setpoint, next_heartbeat) - now, 0.0, 0.02);
    try {
      const std::vector<std::uint8_t> bytes =
          transport_->receive(std::chrono::milliseconds(static_cast<int>(wait * 1e3)));
      now = steadyNow();
      parser_.feed(bytes);
      while (std::optional<Frame> frame = parser_.next()) handle(*frame, now);
      std::optional<CommandLong> command;
      {
        std::lock_guard lock(mutex_);
        if (outgoing_due_ && outgoing_) command = outgoing_;
        outgoing_due_ = false;
      }
      if (command) sendMessage(*command);
      if (now >= next_heartbeat) {
        Heartbeat hb;
        hb.type = mav::kTypeOnboardController;
        hb.autopilot = mav::kAutopilotInvalid;
        hb.system_status = mav::kStateActive;
        sendMessage(hb);
        next_heartbeat = std::max(next_heartbeat + heartbeat_period, now);
      }
      if (now >= next_setpoint) {
        sendSetpoint(now);
        next_setpoint += setpoint_period;
        if (next_setpoint < now) next_setpoint = now + setpoint_period;  // fell behind: no burst
      }
    } catch (const TransportError& e) {
      std::lock_guard lock(mutex_);
      if (now - transport_error_at > 5.0) pushEvent(clock_(), "link", e.what());
      transport_error_at = now;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    checkLink(now);
  }
}

}  // namespace gpa::mavlink
