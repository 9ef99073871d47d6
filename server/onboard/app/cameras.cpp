#include "server/onboard/app/cameras.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "hardware/camera/rig.hpp"

namespace gpa::app {
namespace {

using nlohmann::json;

std::shared_ptr<camera::CaptureStream> openStream(const std::string& option,
                                                  const std::string& role, const std::string& spec,
                                                  const camera::RigCamera& rig, bool depth) {
  camera::StreamSource source;
  try {
    source = camera::parseStreamSource(spec);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(option + ": " + e.what());
  }
  if (source.kind == camera::StreamSource::Kind::kSim) return nullptr;
  if (source.kind == camera::StreamSource::Kind::kGStreamer) {
    if (const std::string why = camera::checkGStreamerPipeline(source.pipeline); !why.empty())
      throw std::invalid_argument(option + ": " + why);
  }
  camera::FrameHealthConfig health;
  health.width = rig.model.intrinsics.width;
  health.height = rig.model.intrinsics.height;
  health.depth = depth;
  health.stall_s = std::max(0.3, 5.0 / rig.rate_hz);
  return std::make_shared<camera::CaptureStream>(role, source, health);
}

json streamJson(const camera::CaptureStream* stream) {
  if (!stream) return {{"source", "sim"}};
  const camera::StreamStatus s = stream->status();
  return {{"source", s.source},   {"state", camera::toString(s.state)},
          {"reason", s.reason},   {"frames", s.frames},
          {"refused", s.refused}, {"opens", s.opens},
          {"rate_hz", s.rate_hz}, {"age_ms", s.age_ms ? json(*s.age_ms) : json(nullptr)},
          {"width", s.width},     {"height", s.height}};
}

}  // namespace

void configureCameras(const CameraOptions& options, session::SessionConfig& session) {
  const bool real = options.fpv != "sim" || options.depth != "sim";
  if (options.rig.empty()) {
    if (real)
      throw std::invalid_argument(
          std::string(options.depth != "sim" ? "--depth" : "--fpv") +
          ": a real camera needs its rig (--rig FILE: its intrinsics and T_body_camera)");
    return;
  }
  camera::Rig rig;
  try {
    rig = camera::loadRig(options.rig);
  } catch (const camera::RigError& e) {
    throw std::invalid_argument(std::string("--rig: ") + e.what());
  }
  session.depth_camera = rig.depth.model;
  session.fpv_camera = rig.fpv.model;
  session.depth_rate = rig.depth.rate_hz;
  session.fpv_rate = std::min(rig.fpv.rate_hz, session.control_rate);
  session.depth_unit_m = rig.depth_unit_m;
  session.depth_stream = openStream("--depth", "depth", options.depth, rig.depth, true);
  session.fpv_stream = openStream("--fpv", "fpv", options.fpv, rig.fpv, false);
}

json camerasJson(const session::SessionConfig& session) {
  return {{"depth", streamJson(session.depth_stream.get())},
          {"fpv", streamJson(session.fpv_stream.get())}};
}

}  // namespace gpa::app
