// One intent estimate (paper Sec. IV, the left half of Fig. 2): the filtered gaze (or, for the
// RC-only baseline, the stick direction) -> registration into the depth image -> the local target
// on the intent ray -> Algorithm 1 -> the topological waypoints and path, and the desired speed
// from the throttle. The gaze filter itself is stateful and stays with the caller.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "planner/geometry/camera.hpp"
#include "planner/geometry/depth_image.hpp"
#include "planner/intent/gaze_filter.hpp"
#include "planner/intent/gaze_registration.hpp"
#include "planner/intent/local_target.hpp"
#include "planner/intent/rc_intent.hpp"
#include "planner/intent/topological_path.hpp"
#include "planner/traj/distance_field.hpp"

namespace gpa::intent {

struct IntentConfig {
  GazeFilterConfig filter;
  RegistrationConfig registration;
  TopologicalPathConfig topology;
  LocalTargetConfig target;
  ThrottleConfig throttle;
  RcIntentConfig rc;

  // One perception range for all: registration.max_range, topology.max_depth and
  // target.perception_range (and the near end for registration and topology).
  void setPerceptionRange(double min_range, double max_range);
};

// Empty when valid, else the first problem, prefixed by its part ("topology.eps: must be
// positive").
std::string validate(const IntentConfig& config);

struct Intent {
  bool valid =
      false;  // false: no direction (gaze lost or off the FPV image, sticks centred); see reason
  std::string reason;                                           // why not valid
  Ray3 ray{Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitX()};  // the intent ray in the world
  GazeRegistration registration;                                // gaze only
  TopologyClusters topology;  // gaze only: Algorithm 1's cluster set C
  bool topology_ran = false;  // false when g_D fell outside the depth image
  LocalTarget target;
  TopologicalPath path;  // start -> waypoints -> local target
};

class IntentEstimator {
 public:
  explicit IntentEstimator(const IntentConfig& config = {});  // throws std::invalid_argument
  const IntentConfig& config() const { return config_; }

  // The gaze intent from the filtered gaze at the drone's pose. `field` (the map) moves the local
  // target off obstacles it knows of; none: only the depth image does. Throws std::invalid_argument
  // when the depth image does not match the depth camera.
  Intent fromGaze(const FilteredGaze& gaze, const geometry::CameraModel& fpv,
                  const geometry::CameraModel& depth_camera, const geometry::Pose& pose,
                  const geometry::DepthImage& depth, const traj::DistanceField* field = nullptr);

  // The RC-only baseline: the stick direction from the drone's position, read about `heading`
  // (RcFrameHold's; none: the pose's), the same local target, a straight path (no gaze, no
  // Algorithm 1).
  Intent fromRc(const RcSticks& sticks, const geometry::CameraModel& depth_camera,
                const geometry::Pose& pose, const geometry::DepthImage& depth,
                const traj::DistanceField* field = nullptr,
                std::optional<double> heading = std::nullopt) const;

 private:
  IntentConfig config_;
  TopologicalPathGenerator generator_;
};

}  // namespace gpa::intent
