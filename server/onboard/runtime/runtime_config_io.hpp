// A flight's whole runtime config as JSON, written and read back exactly (every field, numbers in
// JSON's shortest round trip): what a recording attaches ("config/flight.json") so that a
// recorded flight can be re-run as it was flown (gpa-plan replay). nlohmann-json stays in the .cpp.
#pragma once

#include <string>

#include "planner/geometry/camera.hpp"
#include "server/files/input_error.hpp"
#include "server/onboard/runtime/runtime.hpp"

namespace gpa::runtime {

// Everything a runtime was built from, besides its sources.
struct FlightConfig {
  RuntimeConfig runtime;
  geometry::CameraModel depth_camera, fpv_camera;
  bool rc = false;  // the RC-only baseline's sticks give the intent (else the gaze)
};

// What `runtime` was built from (its config as given, its cameras, its intent).
FlightConfig flightConfigOf(const Runtime& runtime);

// Every key, so that parseFlightConfig gives `config` back to the bit.
std::string flightConfigJson(const FlightConfig& config);
// Every key optional (on top of the defaults), unknown keys are errors, the result validated.
// Throws server::InputError naming the field.
FlightConfig parseFlightConfig(const std::string& json_text);

}  // namespace gpa::runtime
