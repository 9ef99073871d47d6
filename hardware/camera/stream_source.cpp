#include "hardware/camera/stream_source.hpp"

namespace gpa::camera {
namespace {

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string StreamSource::describe() const {
  switch (kind) {
    case Kind::kSim:
      return "sim";
    case Kind::kV4l2:
      return "v4l2:" + device;
    case Kind::kGStreamer:
      return "gst:" + pipeline;
  }
  return "sim";
}

StreamSource parseStreamSource(std::string_view spec) {
  constexpr std::size_t kMaxSpec = 4096;
  if (spec.size() > kMaxSpec)
    throw std::invalid_argument(std::to_string(spec.size()) + " characters, over the limit of " +
                                std::to_string(kMaxSpec));
  if (spec.find('\0') != std::string_view::npos)
    throw std::invalid_argument("contains a NUL character");
  StreamSource s;
  if (spec == "sim") return s;
  if (spec.starts_with("gst:")) {
    const std::string_view pipeline = trimmed(spec.substr(4));
    if (pipeline.empty()) throw std::invalid_argument("gst: the pipeline is empty");
    s.kind = StreamSource::Kind::kGStreamer;
    s.pipeline = std::string(pipeline);
    if (s.pipeline.find("appsink") == std::string::npos)
      s.pipeline += " ! appsink drop=true max-buffers=1 sync=false";
    return s;
  }
  if (spec.starts_with("v4l2:")) {
    spec.remove_prefix(5);
  } else if (!spec.starts_with("/dev/")) {
    throw std::invalid_argument("\"" + std::string(spec.substr(0, 80)) +
                                "\": expected sim, v4l2:/dev/videoN or gst:PIPELINE");
  }
  if (!spec.starts_with("/dev/") || spec.size() <= 5)
    throw std::invalid_argument("v4l2: \"" + std::string(spec.substr(0, 80)) +
                                "\" is not a device path (/dev/videoN)");
  s.kind = StreamSource::Kind::kV4l2;
  s.device = std::string(spec);
  return s;
}

}  // namespace gpa::camera
