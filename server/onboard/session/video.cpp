#include "server/onboard/session/video.hpp"

#include <utility>

#include "hardware/sim/renderer.hpp"
#include "server/onboard/session/fpv_overlay.hpp"
#include "server/onboard/session/jpeg.hpp"

namespace gpa::session {

FpvAnnotations annotate(const FrameRequest& r, const geometry::CameraModel& fpv) {
  const Eigen::Isometry3d camera_from_world =
      (r.pose.worldFromBody() * fpv.body_from_camera).inverse();
  auto project = [&](const Eigen::Vector3d& w) -> std::optional<Eigen::Vector2d> {
    Eigen::Vector2d px;
    if (!fpv.project(camera_from_world * w, px)) return std::nullopt;
    return px;
  };
  FpvAnnotations a;
  if (r.raw_gaze) {
    a.raw_gaze = r.raw_gaze->pixel;
    a.raw_confidence = r.raw_gaze->confidence;
  }
  if (r.fixation.state != intent::GazeState::kLost) {
    a.fixation = r.fixation.pixel;
    a.fixation_state = intent::toString(r.fixation.state);
    a.fixation_support = r.fixation.support;
    a.fixation_window = r.fixation_window;
  }
  for (const Eigen::Vector3d& w : r.waypoints) {
    if (auto px = project(w)) a.waypoints.push_back(*px);
  }
  if (r.local_target) a.local_target = project(*r.local_target);
  a.trajectory = projectPolyline(fpv, camera_from_world, r.trajectory);
  return a;
}

VideoThread::VideoThread(const SessionConfig& config, const Sink& sink)
    : fpv_(config.fpv_camera),
      jpeg_quality_(config.jpeg_quality),
      sink_(sink),
      render_([&] {
        sim::RenderConfig c;
        c.threads = config.render_threads;
        return c;
      }()),
      worker_(Backlog::kNewestWins, [this](FrameRequest& r) { make(r); }) {}

void VideoThread::submit(FrameRequest request) { worker_.submit(std::move(request)); }

void VideoThread::make(FrameRequest& r) {
  const link::RgbImage image =
      r.image ? std::move(*r.image) : sim::renderFpv(r.scenario->world, fpv_, r.pose, {}, render_);
  std::string jpeg = encodeJpeg(image, jpeg_quality_);
  const FpvAnnotations a = annotate(r, fpv_);  // projected with the frame's own pose
  sink_(Topic::kFpvImage, r.ns, compressedImageJson(r.ns, "fpv", jpeg));
  sink_(Topic::kFpvAnnotations, r.ns, imageAnnotationsJson(r.ns, a));
  ++frames_;
}

}  // namespace gpa::session
