// The video thread: renders and JPEG-encodes the FPV frames the control thread asks for, with
// their annotations projected at the frame's own pose, and sends both to the sink. Newest wins:
// a frame asked for while another is being made replaces any frame not yet begun, so video never
// delays the control loop.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hardware/sim/scenario.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "server/session/messages.hpp"
#include "server/session/session.hpp"

namespace gpa::session {

// What the video thread needs for one FPV frame.
struct FrameRequest {
  std::shared_ptr<const sim::Scenario> scenario;
  double t = 0.0;
  std::uint64_t ns = 0;  // its capture time
  geometry::Pose pose;
  std::optional<intent::GazeSample> raw_gaze;
  intent::FilteredGaze fixation;
  int fixation_window = 0;  // the gaze filter's window (samples)
  std::vector<Eigen::Vector3d> waypoints;
  std::optional<Eigen::Vector3d> local_target;
  std::vector<Eigen::Vector3d> trajectory;  // from now on
};

// The annotations of a frame, in the pixels of the camera `fpv` at the frame's pose.
FpvAnnotations annotate(const FrameRequest& request, const geometry::CameraModel& fpv);

class VideoThread {
 public:
  // fpv_camera, jpeg_quality and render_threads from the config; `sink` (called on the video
  // thread) must outlive the VideoThread.
  VideoThread(const SessionConfig& config, const Sink& sink);
  ~VideoThread();  // a frame not yet begun is dropped
  VideoThread(const VideoThread&) = delete;
  VideoThread& operator=(const VideoThread&) = delete;

  void submit(FrameRequest request);       // any thread
  long frames() const { return frames_; }  // frames sent to the sink

 private:
  void loop();

  const geometry::CameraModel fpv_;
  const int jpeg_quality_, render_threads_;
  const Sink& sink_;
  std::atomic<long> frames_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<FrameRequest> request_;
  bool quit_ = false;
  std::thread thread_;
};

}  // namespace gpa::session
