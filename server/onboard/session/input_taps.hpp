// What the runtime consumes and commands, recorded as it does: each tap stands between the
// runtime and one of its sources (or its vehicle), passes every poll(), state() and command()
// through unchanged, and hands a copy of what passed to the sink as a message of a recording
// topic (Topic::kInputGaze ... kOutputSetpoint), stamped with the time it describes. A tap makes
// its message only while the topic is wanted (a recording is open), so an unrecorded flight pays
// nothing. All of them run on the control thread, inside the runtime's tick.
//
// Together they hold the runtime's whole input: every vehicle state it read (the session reads one
// through the tap at every tick too, so the recording has the state at the control rate), every
// depth frame with its pose, every gaze sample, throttle value and stick deflection, with the
// simulation times the runtime saw ("t"), so a recorded flight can be re-run replan by replan.
#pragma once

#include <cstdint>
#include <string>

#include "hardware/link/sensors.hpp"
#include "hardware/link/vehicle.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {

// Where the taps' messages go; everything given must outlive the taps.
struct TapOutput {
  const Sink* sink = nullptr;  // null: nothing is recorded
  const Wanted* wanted = nullptr;
  const std::uint64_t* epoch_ns = nullptr;  // the flight's start on the wall clock (Flight::ns)
  std::string gaze_source;                  // what the gaze samples come from ("browser", "pupil")
  bool wants(Topic topic) const;
  void emit(Topic topic, double t, std::string payload) const;
  std::uint64_t ns(double t) const;
};

class TappedVehicle final : public link::Vehicle {
 public:
  TappedVehicle(link::Vehicle& inner, const TapOutput& out) : inner_(inner), out_(out) {}
  link::VehicleState state() const override;  // each state recorded once (by its time)
  void command(const link::TrajectorySetpoint& setpoint) override;

 private:
  link::Vehicle& inner_;
  const TapOutput& out_;
  mutable double last_t_ = -1.0;
  mutable bool any_ = false;
};

class TappedDepthCamera final : public link::DepthCamera {
 public:
  TappedDepthCamera(link::DepthCamera& inner, const TapOutput& out) : inner_(inner), out_(out) {}
  const geometry::CameraModel& model() const override { return inner_.model(); }
  std::optional<link::DepthFrame> poll(double now) override;

 private:
  link::DepthCamera& inner_;
  const TapOutput& out_;
};

class TappedGazeSource final : public link::GazeSource {
 public:
  TappedGazeSource(link::GazeSource& inner, const TapOutput& out) : inner_(inner), out_(out) {}
  std::vector<intent::GazeSample> poll(double now) override;

 private:
  link::GazeSource& inner_;
  const TapOutput& out_;
};

class TappedThrottleSource final : public link::ThrottleSource {
 public:
  TappedThrottleSource(link::ThrottleSource& inner, const TapOutput& out)
      : inner_(inner), out_(out) {}
  std::optional<link::ThrottleSample> poll(double now) override;

 private:
  link::ThrottleSource& inner_;
  const TapOutput& out_;
};

class TappedSticksSource final : public link::SticksSource {
 public:
  TappedSticksSource(link::SticksSource& inner, const TapOutput& out) : inner_(inner), out_(out) {}
  std::optional<intent::RcSticks> poll(double now) override;  // stamped with the poll's time

 private:
  link::SticksSource& inner_;
  const TapOutput& out_;
};

}  // namespace gpa::session
