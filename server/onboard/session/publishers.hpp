// What a flight sends to the sink, channel by channel, from the control thread: each publisher
// reads the flight as it stands after a tick (or while it is idle) and makes one message, except
// frame(), which hands what an FPV frame needs to the video thread, and course(), which brings
// the course up to date and tells each element resolved since (a "course" event; the scene at
// once, not at its next update). Frames and scene updates nobody listens to are not made.
#pragma once

#include <string>

#include "server/onboard/session/flight.hpp"
#include "server/onboard/session/mapper.hpp"
#include "server/onboard/session/messages.hpp"
#include "server/onboard/session/session.hpp"
#include "server/onboard/session/video.hpp"

namespace gpa::session {

// A replan's /plan/stats message; newest: it is the runtime's last plan (its cost terms and
// duration are added).
PlanStatsMessage planStatsOf(const runtime::ReplanRecord& r, const runtime::Runtime& runtime,
                             bool newest);

class Publishers {
 public:
  // Everything given must outlive the Publishers.
  Publishers(const Sink& sink, const Wanted& wanted, VideoThread& video, Mapper& mapper);

  bool wants(Topic topic) const { return !wanted_ || wanted_(topic); }

  void event(const Flight& f, const std::string& kind,
             const std::string& message);  // /session/events
  void state(const Flight& f);             // /vehicle/state and /tf
  // An FPV frame (/fpv/image, /fpv/annotations): rendered at the flight's pose, or a real
  // camera's frame with its capture time and pose.
  void frame(const Flight& f, std::optional<link::FpvFrame> real = std::nullopt);
  void scene(const Flight& f);                   // /scene
  void metrics(const Flight& f, long overruns);  // /session/metrics
  void replans(Flight& f);                       // /plan/stats, one per replan not yet published
  void course(Flight& f);                        // "course" events
  // The hovering drone of a flight that is not running: its state, a frame and the scene.
  void idle(const Flight& f);
  void flightController(const Flight& f);  // /vehicle/flight_controller (with one only)

 private:
  const Sink& sink_;
  const Wanted& wanted_;
  VideoThread& video_;
  Mapper& mapper_;
};

}  // namespace gpa::session
