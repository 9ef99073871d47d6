// Whether a camera's frames can be trusted, frame by frame (hardware/README.md, Real cameras). A
// frame is refused (and so the stream counts as stale for the runtime) when it is
//   wrong size     not the rig's width x height
//   wrong format   not 8-bit grey or colour for an FPV camera, not 16-bit single-channel depth
//   blank          every pixel alike (8-bit within 2 counts: a covered lens, a dark sensor; depth:
//                  one value everywhere, most often 0 = no return anywhere)
//   frozen         byte for byte the previous frame: a sensor's noise makes two captures differ,
//                  so a repeat is the same buffer delivered again; the stream's state becomes
//                  frozen once the repeats have lasted frozen_s (a repeat is never passed on)
// and the stream is stalled when no frame has come for stall_s. Pure: times are given.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gpa::camera {

// One captured frame, row-major and packed (OpenCV's BGR order for colour).
struct RawFrame {
  int width = 0, height = 0;
  int channels = 0;           // 1 or 3
  int bytes_per_channel = 0;  // 1 (8-bit) or 2 (16-bit, little-endian as the host)
  std::vector<std::uint8_t> data;
  std::int64_t steady_ns = 0;  // capture time on the steady clock
  long number = 0;             // counts the stream's frames from 1
};

enum class StreamState {
  kWaiting,
  kOk,
  kStalled,
  kBlank,
  kFrozen,
  kWrongSize,
  kWrongFormat,
  kFailed
};
const char* toString(StreamState s);  // "waiting", "ok", "stalled", "blank", "frozen", ...

struct FrameHealthConfig {
  int width = 0, height = 0;  // the rig's
  bool depth = false;         // 16-bit single-channel; else 8-bit, 1 or 3 channels
  double stall_s = 0.5;       // no frame for this long: stalled
  double frozen_s = 1.0;      // repeats for this long: frozen
  int blank_range = 2;        // 8-bit: max - min at most this over the image is blank
};

class FrameHealth {
 public:
  explicit FrameHealth(const FrameHealthConfig& config) : config_(config) {}

  // The verdict on a new frame: true when it may be used. Keeps the previous frame to compare.
  bool check(const RawFrame& frame);
  // The stream cannot deliver (it does not open, or it ended): `why` is the reason shown.
  void failed(const std::string& why);
  StreamState state(std::int64_t now_ns) const;
  // Why the state is what it is ("frozen: the same image for 1.3 s", "wrong size: 640 x 480, the
  // rig says 320 x 240"); "" when ok.
  std::string reason(std::int64_t now_ns) const;
  const FrameHealthConfig& config() const { return config_; }

 private:
  void set(StreamState s, std::string why);

  FrameHealthConfig config_;
  StreamState state_ = StreamState::kWaiting;
  std::string why_;
  std::vector<std::uint8_t> previous_;
  std::int64_t last_frame_ns_ = 0;  // the newest frame of any verdict
  bool any_frame_ = false;
  std::int64_t repeats_since_ns_ = -1;  // capture time of the first of the repeated frames
};

}  // namespace gpa::camera
