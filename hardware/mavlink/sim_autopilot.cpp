#include "hardware/mavlink/sim_autopilot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace gpa::mavlink {

namespace {

constexpr double kLandSpeed = 0.7;        // m/s
constexpr double kAutoDisarmAfter = 2.0;  // s on the ground (PX4's COM_DISARM_LAND)
constexpr std::uint16_t kForceDisarm = 21196;

double yawOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  return std::atan2(r(1, 0), r(0, 0));
}

bool probability(double p) { return std::isfinite(p) && p >= 0.0 && p <= 1.0; }

}  // namespace

std::string validate(const LinkFaults& f) {
  if (!probability(f.drop)) return "drop: a probability in 0..1";
  if (!probability(f.corrupt)) return "corrupt: a probability in 0..1";
  if (!(std::isfinite(f.delay_s) && f.delay_s >= 0.0 && f.delay_s <= 10.0))
    return "delay_s: in 0..10 s";
  return "";
}

std::string validate(const SimAutopilotConfig& c) {
  if (c.personality != Autopilot::kPx4 && c.personality != Autopilot::kArduPilot)
    return "personality: PX4 or ArduPilot";
  if (!(std::isfinite(c.telemetry_rate) && c.telemetry_rate >= 1.0 && c.telemetry_rate <= 500.0))
    return "telemetry_rate: in 1..500 Hz";
  if (!(std::isfinite(c.offboard_loss_s) && c.offboard_loss_s > 0.0))
    return "offboard_loss_s: must be positive";
  if (!std::isfinite(c.floor_z) || !c.frames.origin.allFinite() ||
      !std::isfinite(c.frames.north_yaw))
    return "frames, floor_z: must be finite";
  if (c.require_signing && !c.signing_key) return "require_signing: needs a signing key";
  return validate(c.faults);
}

SimAutopilot::SimAutopilot(const SimAutopilotConfig& config, std::unique_ptr<Transport> transport,
                           const Eigen::Vector3d& start, double start_yaw)
    : config_(config), transport_(std::move(transport)), rng_(config.seed) {
  if (const std::string e = validate(config); !e.empty()) throw std::invalid_argument(e);
  if (!transport_) throw std::invalid_argument("transport: none");
  if (!start.allFinite() || !std::isfinite(start_yaw))
    throw std::invalid_argument("start: must be finite");
  local_port_ = transport_->localPort();
  if (config.signing_key) {
    signer_.emplace(*config.signing_key, 0);
    verifier_.emplace(*config.signing_key, config.require_signing);
  }
  faults_ = config.faults;
  mode_ = Mode::kPosctl;
  vehicle_.reset(start, start_yaw, 0.0);
  hold_ = vehicle_.setpoint();
  counters_.transport = transport_->describe();
  thread_ = std::thread([this] { run(); });
}

SimAutopilot::~SimAutopilot() {
  quit_ = true;
  if (thread_.joinable()) thread_.join();
}

double SimAutopilot::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
}

void SimAutopilot::setFaults(const LinkFaults& faults) {
  if (const std::string e = validate(faults); !e.empty()) throw std::invalid_argument(e);
  std::lock_guard lock(mutex_);
  faults_ = faults;
}

void SimAutopilot::takeOver() {
  std::lock_guard lock(mutex_);
  take_over_ = true;
}

SimAutopilotStatus SimAutopilot::status() const {
  std::lock_guard lock(mutex_);
  SimAutopilotStatus s = counters_;
  s.armed = armed_;
  s.mode = modeText();
  const link::VehicleState v = vehicle_.state();
  s.position = v.position;
  s.velocity = v.velocity;
  s.parser = parser_.counters();
  s.heard_companion = heard_companion_;
  s.transport = transport_->describe();
  return s;
}

std::uint32_t SimAutopilot::customMode() const {
  if (config_.personality == Autopilot::kArduPilot) {
    switch (mode_) {
      case Mode::kOffboard:
        return 4;  // GUIDED
      case Mode::kLand:
        return 9;
      case Mode::kPosctl:
        return 16;  // POSHOLD
      case Mode::kLoiter:
        return 5;
    }
  }
  auto px4 = [](std::uint32_t main, std::uint32_t sub) { return (main << 16) | (sub << 24); };
  switch (mode_) {
    case Mode::kOffboard:
      return px4(6, 0);
    case Mode::kLand:
      return px4(4, 6);
    case Mode::kLoiter:
      return px4(4, 3);
    case Mode::kPosctl:
      break;
  }
  return px4(3, 0);
}

std::string SimAutopilot::modeText() const { return modeName(config_.personality, customMode()); }

void SimAutopilot::text(std::uint8_t severity, const std::string& message) {
  StatusText m;
  m.severity = severity;
  m.text = message.substr(0, 50);
  send(m);
}

void SimAutopilot::setMode(Mode mode, double t, const std::string& why) {
  const link::VehicleState s = vehicle_.state();
  if (mode == Mode::kPosctl || mode == Mode::kLoiter) {
    hold_ = {};
    hold_.t = t;
    hold_.position = s.position;
    hold_.yaw = yawOf(s.attitude);
  }
  if (mode == Mode::kLand) {
    land_from_ = s.position;
    land_started_ = t;
  }
  if (mode == Mode::kOffboard) {
    offboard_.reset();
    guided_hold_ = false;
  }
  const bool changed = mode != mode_;
  mode_ = mode;
  if (changed && !why.empty()) text(mav::kSeverityWarning, why);
}

void SimAutopilot::ack(const CommandLong& c, std::uint8_t result) {
  CommandAck a;
  a.command = c.command;
  a.result = result;
  send(a);
}

void SimAutopilot::handleCommand(const CommandLong& c, double t) {
  ++counters_.commands_received;
  const bool ardupilot = config_.personality == Autopilot::kArduPilot;
  switch (c.command) {
    case mav::kCmdComponentArmDisarm: {
      if (c.param1 > 0.5f) {
        if (!armed_) {
          armed_ = true;
          landed_ = false;
          const link::VehicleState s = vehicle_.state();
          vehicle_.reset(s.position, yawOf(s.attitude), t);  // spun up, hovering where it stands
          hold_ = vehicle_.setpoint();
          text(mav::kSeverityInfo, "Armed by external command");
        }
        return ack(c, mav::kResultAccepted);
      }
      if (armed_ && !landed_ && std::lround(c.param2) != kForceDisarm) {
        text(mav::kSeverityCritical, "Disarming denied: not landed");
        return ack(c, mav::kResultDenied);
      }
      if (armed_) text(mav::kSeverityInfo, "Disarmed by external command");
      armed_ = false;
      landed_ = true;
      return ack(c, mav::kResultAccepted);
    }
    case mav::kCmdDoSetMode: {
      if ((std::lround(c.param1) & mav::kModeFlagCustomModeEnabled) == 0)
        return ack(c, mav::kResultUnsupported);
      const long main = std::lround(c.param2), sub = std::lround(c.param3);
      std::optional<Mode> wanted;
      bool needs_stream = false;
      if (ardupilot) {
        if (main == 4) wanted = Mode::kOffboard;
        if (main == 5) wanted = Mode::kLoiter;
        if (main == 9) wanted = Mode::kLand;
        if (main == 16) wanted = Mode::kPosctl;
      } else {
        if (main == 6) wanted = Mode::kOffboard, needs_stream = true;
        if (main == 3) wanted = Mode::kPosctl;
        if (main == 4 && sub == 3) wanted = Mode::kLoiter;
        if (main == 4 && sub == 6) wanted = Mode::kLand;
      }
      if (!wanted) return ack(c, mav::kResultUnsupported);
      if (needs_stream) {
        const auto recent = std::count_if(setpoint_times_.begin(), setpoint_times_.end(),
                                          [&](double s) { return s > t - 1.0; });
        if (recent < 2 || setpoint_times_.back() < t - config_.offboard_loss_s) {
          text(mav::kSeverityCritical, "Switching to Offboard is currently not possible");
          return ack(c, mav::kResultTemporarilyRejected);
        }
      }
      if (*wanted != mode_) setMode(*wanted, t);
      return ack(c, mav::kResultAccepted);
    }
    case mav::kCmdNavLand:
      if (mode_ != Mode::kLand) setMode(Mode::kLand, t);
      return ack(c, mav::kResultAccepted);
    default:
      return ack(c, mav::kResultUnsupported);
  }
}

void SimAutopilot::handle(const Frame& frame, double t) {
  if (verifier_) {
    if (!verifier_->verify(frame).empty()) {
      ++counters_.signature_refused;
      return;
    }
  }
  Message message;
  try {
    message = decodePayload(frame.msgid, frame.payload);
  } catch (const DecodeError&) {
    return;
  }
  ++counters_.frames_in;
  auto for_us = [&](std::uint8_t system) { return system == 0 || system == config_.system_id; };
  if (const auto* hb = std::get_if<Heartbeat>(&message)) {
    if (hb->autopilot == mav::kAutopilotInvalid) heard_companion_ = true;
  } else if (const auto* c = std::get_if<CommandLong>(&message)) {
    if (for_us(c->target_system)) handleCommand(*c, t);
  } else if (const auto* sp = std::get_if<SetPositionTargetLocalNed>(&message)) {
    if (!for_us(sp->target_system) || sp->coordinate_frame != mav::kFrameLocalNed) return;
    const std::uint16_t position_bits = type_mask::kX | type_mask::kY | type_mask::kZ;
    if ((sp->type_mask & position_bits) != 0) return;  // this autopilot tracks positions only
    link::TrajectorySetpoint s = fromSetpointMessage(config_.frames, *sp);
    if ((sp->type_mask & type_mask::kYaw) != 0) s.yaw = yawOf(vehicle_.state().attitude);
    s.t = t;
    if (!link::validate(s).empty()) return;
    ++counters_.setpoints_received;
    setpoint_times_.push_back(t);
    while (setpoint_times_.size() > 200 || setpoint_times_.front() < t - 2.0)
      setpoint_times_.pop_front();
    if (mode_ == Mode::kOffboard) {
      offboard_ = s;
      guided_hold_ = false;
    }
  }
}

void SimAutopilot::fly(double t) {
  if (take_over_) {
    take_over_ = false;
    setMode(Mode::kPosctl, t, "Safety pilot: position mode (RC)");
  }
  if (!armed_) return;  // idle on its stand: the physics still
  if (mode_ == Mode::kOffboard) {
    const bool lost =
        setpoint_times_.empty() || setpoint_times_.back() < t - config_.offboard_loss_s;
    if (lost && config_.personality == Autopilot::kPx4) {
      setMode(Mode::kLoiter, t, "Failsafe: offboard signal lost, holding");
    } else if ((lost || !offboard_) && !guided_hold_) {  // GUIDED: stop and hold where it is
      const link::VehicleState s = vehicle_.state();
      link::TrajectorySetpoint h;
      h.t = t;
      h.position = s.position;
      h.yaw = yawOf(s.attitude);
      offboard_ = h;
      guided_hold_ = true;
    }
  }
  switch (mode_) {
    case Mode::kOffboard:
      if (offboard_) vehicle_.command(*offboard_);
      break;
    case Mode::kPosctl:
    case Mode::kLoiter:
      vehicle_.command(hold_);
      break;
    case Mode::kLand: {
      const double target = config_.floor_z + 0.02;
      link::TrajectorySetpoint s;
      s.position = land_from_;
      s.position.z() = std::max(target, land_from_.z() - kLandSpeed * (t - land_started_));
      if (s.position.z() > target) s.velocity.z() = -kLandSpeed;
      s.yaw = hold_.yaw;
      vehicle_.command(s);
      const link::VehicleState v = vehicle_.state();
      if (!landed_ && std::abs(v.position.z() - target) < 0.05 && v.velocity.norm() < 0.1) {
        landed_ = true;
        landed_at_ = t;
        text(mav::kSeverityInfo, "Landing detected");
      }
      break;
    }
  }
  vehicle_.advanceTo(t);
  if (landed_ && mode_ == Mode::kLand && t - landed_at_ > kAutoDisarmAfter) {
    armed_ = false;
    text(mav::kSeverityInfo, "Disarmed by landing");
  }
}

void SimAutopilot::sendTelemetry(double t) {
  const link::VehicleState s = vehicle_.state();
  const FrameConvention& c = config_.frames;
  const auto ms = static_cast<std::uint32_t>(std::llround(t * 1e3));
  LocalPositionNed p;
  p.time_boot_ms = ms;
  const Eigen::Vector3f pos = worldToNedPoint(c, s.position).cast<float>();
  const Eigen::Vector3f vel = worldToNedVector(c, s.velocity).cast<float>();
  p.x = pos.x(), p.y = pos.y(), p.z = pos.z();
  p.vx = vel.x(), p.vy = vel.y(), p.vz = vel.z();
  send(p);
  AttitudeQuaternion a;
  a.time_boot_ms = ms;
  const Eigen::Quaterniond q = worldFluToNedFrd(c, s.attitude);
  a.q1 = static_cast<float>(q.w()), a.q2 = static_cast<float>(q.x());
  a.q3 = static_cast<float>(q.y()), a.q4 = static_cast<float>(q.z());
  const Eigen::Vector3f rates = frdToFlu(s.angular_velocity).cast<float>();
  a.rollspeed = rates.x(), a.pitchspeed = rates.y(), a.yawspeed = rates.z();
  send(a);
}

std::vector<std::uint8_t> SimAutopilot::afflict(std::vector<std::uint8_t> bytes) {
  if (faults_.cut || bytes.empty()) return {};
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (faults_.drop > 0.0 && u(rng_) < faults_.drop) {
    ++counters_.frames_dropped;
    return {};
  }
  if (faults_.corrupt > 0.0 && u(rng_) < faults_.corrupt) {
    std::uniform_int_distribution<std::size_t> at(0, bytes.size() - 1);
    std::uniform_int_distribution<int> bit(0, 7);
    bytes[at(rng_)] ^= static_cast<std::uint8_t>(1u << bit(rng_));
    ++counters_.frames_corrupted;
  }
  return bytes;
}

void SimAutopilot::send(const Message& m) {
  FrameHeader header;
  header.seq = seq_++;
  header.sysid = config_.system_id;
  header.compid = config_.component_id;
  std::vector<std::uint8_t> bytes = encodeOutgoing(signer_, m, header);
  bytes = afflict(std::move(bytes));
  if (bytes.empty()) return;
  outbox_.push_back({now() + faults_.delay_s, std::move(bytes)});
}

void SimAutopilot::deliver(double t) {
  while (!outbox_.empty() && outbox_.front().due <= t) {
    try {
      if (transport_->send(outbox_.front().bytes)) ++counters_.frames_out;
    } catch (const TransportError&) {
      // A vanished peer: the frame is lost, as on a radio link.
    }
    outbox_.pop_front();
  }
  while (!inbox_.empty() && inbox_.front().due <= t) {
    parser_.feed(inbox_.front().bytes);
    inbox_.pop_front();
    while (std::optional<Frame> frame = parser_.next()) handle(*frame, t);
  }
}

void SimAutopilot::run() {
  const double telemetry_period = 1.0 / config_.telemetry_rate;
  double next_telemetry = 0.0, next_second = 0.0, next_target = 0.0;
  while (!quit_) {
    std::vector<std::uint8_t> bytes;
    try {
      bytes = transport_->receive(std::chrono::milliseconds(2));
    } catch (const TransportError&) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const double t = now();
    std::lock_guard lock(mutex_);
    if (!bytes.empty()) {
      bytes = afflict(std::move(bytes));
      if (!bytes.empty()) inbox_.push_back({t + faults_.delay_s, std::move(bytes)});
    }
    deliver(t);
    fly(t);
    if (t >= next_telemetry) {
      sendTelemetry(t);
      next_telemetry = std::max(next_telemetry + telemetry_period, t);
    }
    if (t >= next_second) {
      Heartbeat hb;
      hb.type = mav::kTypeQuadrotor;
      hb.autopilot = config_.personality == Autopilot::kArduPilot ? mav::kAutopilotArdupilotMega
                                                                  : mav::kAutopilotPx4;
      hb.base_mode = mav::kModeFlagCustomModeEnabled | (armed_ ? mav::kModeFlagSafetyArmed : 0);
      hb.custom_mode = customMode();
      hb.system_status = armed_ ? mav::kStateActive : mav::kStateStandby;
      send(hb);
      SysStatus st;
      st.voltage_battery = static_cast<std::uint16_t>(std::lround(16800.0 - 2.0 * t));  // 4S
      st.current_battery = armed_ ? 1200 : 50;
      st.battery_remaining = static_cast<std::int8_t>(std::clamp(100.0 - t / 36.0, 0.0, 100.0));
      send(st);
      ExtendedSysState ext;
      ext.landed_state = !armed_ || landed_     ? mav::kLandedStateOnGround
                         : mode_ == Mode::kLand ? mav::kLandedStateLanding
                                                : mav::kLandedStateInAir;
      send(ext);
      next_second = std::max(next_second + 1.0, t);
    }
    if (t >= next_target && armed_) {
      const link::TrajectorySetpoint& tracked = vehicle_.setpoint();
      const SetPositionTargetLocalNed sp = toSetpointMessage(config_.frames, tracked);
      PositionTargetLocalNed echo;
      echo.time_boot_ms = static_cast<std::uint32_t>(std::llround(t * 1e3));
      echo.type_mask = sp.type_mask;
      echo.x = sp.x, echo.y = sp.y, echo.z = sp.z, echo.vx = sp.vx, echo.vy = sp.vy;
      echo.vz = sp.vz, echo.afx = sp.afx, echo.afy = sp.afy, echo.afz = sp.afz, echo.yaw = sp.yaw;
      send(echo);
      next_target = t + 0.1;
    }
    deliver(t);
  }
}

}  // namespace gpa::mavlink
