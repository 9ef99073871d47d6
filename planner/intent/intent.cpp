#include "planner/intent/intent.hpp"

#include <stdexcept>

namespace gpa::intent {

void IntentConfig::setPerceptionRange(double min_range, double max_range) {
  registration.min_range = min_range;
  registration.max_range = max_range;
  topology.min_depth = min_range;
  topology.max_depth = max_range;
  target.perception_range = max_range;
}

std::string validate(const IntentConfig& c) {
  auto prefixed = [](const char* part, const std::string& e) {
    return e.empty() ? e : std::string(part) + "." + e;
  };
  if (std::string e = prefixed("filter", validate(c.filter)); !e.empty()) return e;
  const RegistrationConfig& r = c.registration;
  if (!(r.min_range >= 0.0 && r.max_range > r.min_range))
    return "registration.max_range: must exceed min_range";
  if (!(r.step > 0.0)) return "registration.step: must be positive";
  if (!(r.surface_tolerance >= 0.0)) return "registration.surface_tolerance: must not be negative";
  if (std::string e = prefixed("topology", validate(c.topology)); !e.empty()) return e;
  if (std::string e = prefixed("target", validate(c.target)); !e.empty()) return e;
  if (std::string e = prefixed("throttle", validate(c.throttle)); !e.empty()) return e;
  return prefixed("rc", validate(c.rc));
}

namespace {
IntentConfig validated(const IntentConfig& c) {
  if (const std::string e = validate(c); !e.empty())
    throw std::invalid_argument("intent config: " + e);
  return c;
}
}  // namespace

IntentEstimator::IntentEstimator(const IntentConfig& config)
    : config_(validated(config)), generator_(config.topology) {}

Intent IntentEstimator::fromGaze(const FilteredGaze& gaze, const geometry::CameraModel& fpv,
                                 const geometry::CameraModel& depth_camera,
                                 const geometry::Pose& pose, const geometry::DepthImage& depth,
                                 const traj::DistanceField* field) {
  Intent out;
  if (gaze.state == GazeState::kLost) {
    out.reason = "gaze lost";
    return out;
  }
  if (!fpv.inImage(gaze.pixel)) {
    out.reason = "gaze off the FPV image";  // the operator looks away from the video
    return out;
  }
  out.valid = true;
  out.ray = gazeRay(gaze.pixel, fpv, pose);
  out.registration = registerGaze(gaze.pixel, fpv, depth_camera, pose, depth, config_.registration);
  const GazeRegistration& r = out.registration;
  const std::optional<double> surface =
      r.hit_surface ? std::optional<double>(r.range) : std::nullopt;
  out.target = localTarget(out.ray, surface, config_.target, field);
  if (r.in_depth_image) {
    out.topology = generator_.generate(depth, depth_camera, pose, r.depth_pixel);
    out.topology_ran = true;
  }
  // g_B: the line from the drone through g_D's 3-D point.
  out.path = topologicalPath(out.topology.clusters, pose.position, r.point_world, out.target.point,
                             config_.topology.min_waypoint_spacing);
  return out;
}

Intent IntentEstimator::fromRc(const RcSticks& sticks, const geometry::CameraModel& depth_camera,
                               const geometry::Pose& pose, const geometry::DepthImage& depth,
                               const traj::DistanceField* field,
                               std::optional<double> heading) const {
  Intent out;
  const std::optional<Eigen::Vector3d> direction =
      rcDirection(sticks, heading ? *heading : headingOf(pose), config_.rc);
  if (!direction) {
    out.reason = "sticks centred";
    return out;
  }
  out.valid = true;
  out.ray = {pose.position, *direction};
  const std::optional<double> surface =
      surfaceAlongRay(out.ray, depth_camera, pose, depth, config_.registration);
  // The same local-target rules as the gaze's (the paper gives none of its own for the sticks).
  out.target = localTarget(out.ray, surface, config_.target, field);
  out.path.path = {pose.position, out.target.point};
  return out;
}

}  // namespace gpa::intent
