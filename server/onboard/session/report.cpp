#include "server/onboard/session/report.hpp"

namespace gpa::session {

FlightReport makeReport(const Flight& f) {
  FlightReport r;
  r.scenario = f.scenario->name;
  r.flight = f.flight;
  r.options = f.options;
  r.end = f.state == RunState::kFinished ? f.end : toString(f.state);
  r.sim_time_s = f.t;
  r.started_at_ns = f.started_at_ns;
  r.desired_speed = f.scenario->task.desired_speed;
  r.metrics = f.recorder.metrics();
  const runtime::RuntimeStats& stats = f.runtime->stats();
  r.replans = stats.replans;
  r.failures = stats.failures;
  r.brakes = stats.brakes;
  r.flight_config = runtime::flightConfigOf(*f.runtime);
  return r;
}

}  // namespace gpa::session
