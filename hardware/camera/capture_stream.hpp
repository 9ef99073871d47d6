// A real camera's stream (hardware/README.md, Real cameras): a thread of its own opens the source
// (a V4L2 device or a GStreamer pipeline, through OpenCV's videoio), reads frame after frame,
// stamps each when it is captured and judges it (FrameHealth); the newest frame that passed waits
// for the camera's user, who takes it once. A source that does not open, or ends (a device
// unplugged), is retried every second, so a camera that comes back is used again.
//
// Capture time: a V4L2 buffer's own timestamp (the driver's, on the steady clock) when it is
// plausible (within 1 s before the read returned), else the moment the read returned; a GStreamer
// frame is stamped when it reaches the appsink (the pipeline's own latency is not counted).
//
// OpenCV's read cannot be interrupted: a stream stopped while a read waits for a frame that never
// comes leaves its thread to the process's exit (after 1 s), holding only its own state.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "hardware/camera/frame_health.hpp"
#include "hardware/camera/stream_source.hpp"

namespace gpa::camera {

struct StreamStatus {
  std::string role;    // "fpv" or "depth"
  std::string source;  // StreamSource::describe()
  StreamState state = StreamState::kWaiting;
  std::string reason;    // "" when ok
  long frames = 0;       // read from the source
  long refused = 0;      // refused by the health check (wrong size or format, blank, repeats)
  long opens = 0;        // times the source was opened
  double rate_hz = 0.0;  // frames that passed in the last second
  std::optional<double> age_ms;  // of the newest frame that passed
  int width = 0, height = 0;     // of the newest frame read
};

class CaptureStream {
 public:
  // Starts the thread. `health.width/height` are the rig's; `role` names it in messages.
  CaptureStream(std::string role, const StreamSource& source, const FrameHealthConfig& health);
  ~CaptureStream();
  CaptureStream(const CaptureStream&) = delete;
  CaptureStream& operator=(const CaptureStream&) = delete;

  // The newest frame that passed, captured since the last take, if any.
  std::optional<RawFrame> take();
  StreamStatus status() const;
  const std::string& role() const;

  struct Shared;

 private:
  std::shared_ptr<Shared> shared_;
};

std::int64_t steadyNowNs();

// "" when GStreamer parses the pipeline with every element it names installed, else why not
// ("the pipeline does not parse: no element \"v4l2srcc\""). Nothing is started.
std::string checkGStreamerPipeline(const std::string& pipeline);

}  // namespace gpa::camera
