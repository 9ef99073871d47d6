#include "server/onboard/session/input_taps.hpp"

#include <algorithm>
#include <cmath>

#include "server/onboard/session/messages.hpp"

namespace gpa::session {

bool TapOutput::wants(Topic topic) const {
  return sink && *sink && (!wanted || !*wanted || (*wanted)(topic));
}

std::uint64_t TapOutput::ns(double t) const {
  return *epoch_ns + static_cast<std::uint64_t>(std::llround(std::max(0.0, t) * 1e9));
}

void TapOutput::emit(Topic topic, double t, std::string payload) const {
  (*sink)(topic, ns(t), std::move(payload));
}

link::VehicleState TappedVehicle::state() const {
  link::VehicleState s = inner_.state();
  if ((!any_ || s.t != last_t_) && out_.wants(Topic::kInputVehicle)) {
    VehicleSampleMessage m;
    m.t = s.t;
    m.p = s.position;
    m.v = s.velocity;
    m.a = s.acceleration;
    m.q = s.attitude;
    m.w = s.angular_velocity;
    m.armed = s.armed;
    out_.emit(Topic::kInputVehicle, s.t, vehicleSampleJson(out_.ns(s.t), m));
  }
  any_ = true;
  last_t_ = s.t;
  return s;
}

void TappedVehicle::command(const link::TrajectorySetpoint& s) {
  inner_.command(s);
  if (!out_.wants(Topic::kOutputSetpoint)) return;
  SetpointMessage m;
  m.t = s.t;
  m.p = s.position;
  m.v = s.velocity;
  m.a = s.acceleration;
  m.j = s.jerk;
  m.yaw = s.yaw;
  m.yaw_rate = s.yaw_rate;
  out_.emit(Topic::kOutputSetpoint, s.t, setpointJson(out_.ns(s.t), m));
}

std::optional<link::DepthFrame> TappedDepthCamera::poll(double now) {
  std::optional<link::DepthFrame> f = inner_.poll(now);
  if (!f) return f;
  if (out_.wants(Topic::kInputDepth)) {
    // In whole millimetres (16UC1) when that keeps the very image, as it does for a D435's z16
    // stream and the simulated camera's millimetre frames; else in metres (32FC1), so that a
    // re-run sees what the runtime saw, to the bit.
    const geometry::DepthImage& image = f->image;
    std::vector<std::uint16_t> mm(image.depth.size());
    bool whole_mm = true;
    for (std::size_t i = 0; i < mm.size() && whole_mm; ++i) {
      const float d = image.depth[i];
      const double rounded = std::isfinite(d) && d > 0.0f ? std::round(d * 1000.0) : 0.0;
      mm[i] = rounded <= 65535.0 ? static_cast<std::uint16_t>(rounded) : 0;
      whole_mm = static_cast<float>(mm[i]) * 0.001f == d;  // (a NaN or a negative: metres)
    }
    out_.emit(
        Topic::kInputDepth, f->t,
        whole_mm ? rawImage16Json(out_.ns(f->t), "depth", image.width, image.height, mm)
                 : rawImage32FJson(out_.ns(f->t), "depth", image.width, image.height, image.depth));
  }
  if (out_.wants(Topic::kInputDepthPose))
    out_.emit(
        Topic::kInputDepthPose, f->t,
        poseInFrameJson(out_.ns(f->t), f->t, now, "world", f->pose.position, f->pose.orientation));
  return f;
}

std::vector<intent::GazeSample> TappedGazeSource::poll(double now) {
  std::vector<intent::GazeSample> samples = inner_.poll(now);
  if (!samples.empty() && out_.wants(Topic::kInputGaze))
    for (const intent::GazeSample& g : samples)
      out_.emit(Topic::kInputGaze, g.t,
                inputGazeJson(out_.ns(g.t), g.t, now, g.pixel.x(), g.pixel.y(), g.confidence,
                              out_.gaze_source));
  return samples;
}

std::optional<link::ThrottleSample> TappedThrottleSource::poll(double now) {
  std::optional<link::ThrottleSample> s = inner_.poll(now);
  if (s && out_.wants(Topic::kInputThrottle))
    out_.emit(Topic::kInputThrottle, s->t, inputThrottleJson(out_.ns(s->t), s->t, now, s->value));
  return s;
}

std::optional<intent::RcSticks> TappedSticksSource::poll(double now) {
  std::optional<intent::RcSticks> s = inner_.poll(now);
  if (s && out_.wants(Topic::kInputSticks))
    out_.emit(Topic::kInputSticks, now,
              inputSticksJson(out_.ns(now), now, s->roll, s->pitch, s->climb));
  return s;
}

}  // namespace gpa::session
