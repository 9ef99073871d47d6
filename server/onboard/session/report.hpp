// A flight's report: its outcome so far (or at its end) with the paper's ground-truth metrics
// (eval::computeMetrics) over the trace its flight recorder kept while it flew.
#pragma once

#include "server/onboard/session/flight.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {

// The metrics are the flight recorder's, as a trial's: the session's FPV camera and the
// flight's true drone radius (without the map's allowance). Control thread.
FlightReport makeReport(const Flight& f);

}  // namespace gpa::session
