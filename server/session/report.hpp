// A flight's report: its outcome so far (or at its end) with the paper's ground-truth metrics
// (eval::computeMetrics) over the trace recorded while it flew.
#pragma once

#include "server/session/flight.hpp"
#include "server/session/session.hpp"

namespace gpa::session {

// The metrics with the FPV camera `fpv` and the flight's true drone radius (without the map's
// allowance), as a trial's. Control thread.
FlightReport makeReport(const Flight& f, const geometry::CameraModel& fpv);

}  // namespace gpa::session
