// gpa-server's cameras (--rig, --fpv, --depth; hardware/README.md, Real cameras): the rig's
// camera models and rates in the session's config, and a CaptureStream for each camera that is
// not simulated; and their state for the status service.
#pragma once

#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "server/onboard/session/session.hpp"

namespace gpa::app {

struct CameraOptions {
  std::filesystem::path rig;  // "": the session's cameras as they are (the simulator's rig)
  std::string fpv = "sim";    // sim, v4l2:/dev/videoN or gst:PIPELINE
  std::string depth = "sim";
};

// Throws std::invalid_argument naming the option ("--depth: a real camera needs its rig (--rig
// FILE)", "--rig: rigs/x.json: fpv.intrinsics.fx: must be positive, got -1", "--fpv: cannot
// open gst:...: the pipeline does not parse: no element \"v4l2srcc\"").
void configureCameras(const CameraOptions& options, session::SessionConfig& session);

// {"depth": {...}, "fpv": {...}}: each {source: "sim"} or a real stream's state
// (camera::StreamStatus: source, state, reason, frames, refused, opens, rate_hz, age_ms, width,
// height).
nlohmann::json camerasJson(const session::SessionConfig& session);

}  // namespace gpa::app
