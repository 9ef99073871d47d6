// The video thread: renders and JPEG-encodes the FPV frames the control thread asks for, with
// their annotations projected at the frame's own pose, and sends both to the sink. Newest wins
// (a newest-wins JobWorker): a frame asked for while another is being made replaces any frame not
// yet begun, so video never delays the control loop. An exception while making a frame ends the
// process (JobWorker without on_error), as one escaping any thread does.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "hardware/sim/renderer.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "server/onboard/session/job_worker.hpp"
#include "server/onboard/session/messages.hpp"
#include "server/onboard/session/session.hpp"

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
  std::optional<link::RgbImage> image;      // a real camera's frame; none: rendered at `pose`
};

// The annotations of a frame, in the pixels of the camera `fpv` at the frame's pose.
FpvAnnotations annotate(const FrameRequest& request, const geometry::CameraModel& fpv);

class VideoThread {
 public:
  // fpv_camera, jpeg_quality and render_threads from the config; `sink` (called on the video
  // thread) must outlive the VideoThread.
  VideoThread(const SessionConfig& config, const Sink& sink);
  ~VideoThread() = default;  // a frame not yet begun is dropped, the one being made finished
  VideoThread(const VideoThread&) = delete;
  VideoThread& operator=(const VideoThread&) = delete;

  void submit(FrameRequest request);       // any thread
  long frames() const { return frames_; }  // frames sent to the sink

 private:
  void make(FrameRequest& request);  // on the worker's thread

  const geometry::CameraModel fpv_;
  const int jpeg_quality_;
  const Sink& sink_;
  const sim::RenderConfig render_;
  std::atomic<long> frames_{0};
  JobWorker<FrameRequest> worker_;  // last: it runs make() once everything above is made
};

}  // namespace gpa::session
