// The per-trial metrics of the paper's evaluation (Sec. VI), computed from the simulator's ground
// truth on a recorded trace: pure functions, no clocks or files. The trial runner records the
// trace (one sample per 100 Hz control tick, every successful replan's path, the body pose at each
// FPV frame); gpa-eval prints what computeMetrics returns. Times are relative to the first
// sample's t. A metric that has nothing to measure is std::nullopt (JSON null), never a made-up
// number.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "hardware/sim/scenario.hpp"
#include "hardware/sim/world.hpp"
#include "planner/geometry/camera.hpp"

namespace gpa::eval {

struct TraceSample {  // one control tick (100 Hz)
  double t = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
  double desired_speed = 0.0;  // m/s the throttle asks for at this tick
  bool flying = false;         // the runtime was following a plan (not hover, not braking)
  double yaw = 0.0;            // rad, the body's heading (where the cameras look)
};
struct PlannedPath {  // one successful replan
  double t = 0.0;
  int target = -1;  // index into the course (0..N-1) the operator meant to take then; -1 none
  std::vector<Eigen::Vector3d> points;  // the planned trajectory sampled every ~0.05 s
};
struct FpvView {
  double t = 0.0;
  geometry::Pose pose;
};  // the body pose at each FPV frame
struct Trace {
  std::vector<TraceSample> samples;
  std::vector<PlannedPath> plans;
  std::vector<FpvView> views;
};

struct MetricsConfig {
  double drone_radius = 0.2;            // m: contact when the centre is nearer a surface
  double pass_search_radius = 3.0;      // m: a plane crossing farther from the element's centre
                                        // is not an attempt at that element
  double fully_visible_fraction = 0.9;  // of the grid rays that hit the obstacle, reaching it first
  int visibility_grid = 12;             // rays per side over the obstacle's projected rectangle
  double visibility_band = 0.5;         // m: only the obstacle's part within this of the camera's
                                        // height must be in view (a 3 m pillar 2 m away never
                                        // fits the image; what the drone must see is what is in
                                        // its way); 0: the whole obstacle
  double cruise_fraction = 0.9;         // cruise starts at |v| >= this * desired speed
};
std::string validate(const MetricsConfig& config);  // empty when valid, else what is wrong

// ---- 1. The course: success rate S = N_success / N_sum --------------------------------------
// Elements are resolved in order. The current element i is resolved at the first segment of
// consecutive samples that crosses its plane forwards (World::passes, direction +1) at a point
// within pass_search_radius of its centre; a crossing of the infinite plane farther away is no
// attempt. It is a success when the crossing is inside the opening (margin 0), else a miss; then
// element i + 1 becomes current (tested on the rest of the same segment). Crossing an element
// that is not current counts for nothing.
struct ElementResult {
  int primitive = -1;  // world index
  bool resolved = false, success = false;
  double time = 0.0;       // s, the crossing, interpolated within the segment
  int sample = -1;         // index of the segment's end sample
  double clearance = 0.0;  // m inside the opening's edge at the crossing (< 0: outside)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // the crossing point
};
struct CourseResult {
  std::vector<ElementResult> elements;  // one per course element, in course order
  int resolved = 0, passed = 0, total = 0;
  std::optional<double> success_rate;  // passed / total; nullopt for an empty course
  bool complete() const { return resolved == total; }
};
CourseResult course(const sim::World& world, const std::vector<int>& course,
                    const std::vector<TraceSample>& samples, const MetricsConfig& config = {});

// ---- 2. Finish time ----------------------------------------------------------------------------
// With a goal: the first sample within goal.radius of it at or after the sample that resolved the
// last course element (any sample for an empty course). Without: the time the last element was
// resolved (nullopt for an empty course: there is nothing to finish). nullopt if not finished.
std::optional<double> finishTime(const CourseResult& course, const std::optional<sim::Goal>& goal,
                                 const std::vector<TraceSample>& samples);

// ---- 3. Topological stability T_s = N_sum / sum_i (N_switch)_i (the paper's Eq.) ----------------
// A planned path whose target is element i is inconsistent with the intent when its first forward
// crossing of element i's plane within pass_search_radius of its centre (World::passes on the
// path's consecutive points, margin 0) misses the opening, consistent when it goes through; a
// path that does not reach the plane there yet is undetermined and leaves the state as it was.
// (N_switch)_i counts the plans for element i that turn the state inconsistent (from consistent,
// or from the initial undetermined: the first determined plan counts if inconsistent). Plans with
// no target (or one outside the course) are ignored. stability = N / total; nullopt when total is
// 0 (no switch at all: infinitely stable).
struct StabilityResult {
  std::vector<int> switches;  // (N_switch)_i per course element
  int total = 0;
  std::optional<double> stability;
};
StabilityResult topologicalStability(const sim::World& world, const std::vector<int>& course,
                                     const std::vector<PlannedPath>& plans,
                                     const MetricsConfig& config = {});

// ---- 4. Collisions and clearance
// ----------------------------------------------------------------- Contact: the true signed
// distance of the drone's centre below drone_radius (the floor counts); a run of consecutive
// contact samples is one episode. Clearance: signed distance - drone_radius, surface to surface
// (negative: penetration), its minimum over the samples with the primitive.
struct CollisionResult {
  int episodes = 0;
  std::optional<double> min_clearance;  // m; nullopt without samples
  int min_primitive = -1;               // world index at the minimum, -1 none
  double min_time = 0.0;                // s, when
};
CollisionResult collisions(const sim::World& world, const std::vector<TraceSample>& samples,
                           const MetricsConfig& config = {});

// ---- 5. Speed
// ------------------------------------------------------------------------------------- The cruise
// samples: the flying samples from the first flying sample with a positive desired speed and |v| >=
// cruise_fraction * desired_speed onwards (the acceleration from rest is not the speed the operator
// asked for). Over them: the mean and the population standard deviation of |v| and the mean desired
// speed (nullopt when there is none). max_speed: over all samples.
struct SpeedResult {
  std::optional<double> mean, stddev, mean_desired;
  std::optional<double> rms_error;  // sqrt(mean (|v| - desired)^2), m/s: how well it keeps it
  double max = 0.0;
  int cruise_samples = 0;
  std::optional<double> cruise_start;  // s
};
SpeedResult speed(const std::vector<TraceSample>& samples, const MetricsConfig& config = {});

// ---- 6. First seen (surprise obstacles, Sec. VI-D)
// ------------------------------------------------- For each surprise obstacle of the world, in
// world index order: the distance from the FPV camera centre to its surface
// (World::primitiveDistance) at the first view where it is fully in view. Fully in view: the 8
// corners of its tight bounds (World::primitiveBounds; with a visibility_band, cut to the camera's
// height +- the band) project in front of the camera and inside the image, and of the rays through
// the centres of a visibility_grid x visibility_grid grid of cells over the projected corners'
// bounding rectangle that hit the obstacle cast against it alone (primitiveRaycast), at least
// fully_visible_fraction reach it first in the whole world (World::raycast hits that primitive, or
// another surface within 1e-6 m of the same range). Camera pose: view.pose.worldFromBody() *
// fpv.body_from_camera.
struct FirstSeen {
  int primitive = -1;
  std::string id;
  std::optional<double> distance;  // m; nullopt if never fully in view
  std::optional<double> time;      // s, the view's t relative to the first view's t
};
std::vector<FirstSeen> firstSeen(const sim::World& world, const std::vector<FpvView>& views,
                                 const geometry::CameraModel& fpv,
                                 const MetricsConfig& config = {});
// The fraction of the grid rays that hit primitive i alone and reach it first (nullopt when the
// corners do not all project into the image or no ray hits it); firstSeen's test, for one view.
std::optional<double> visibleFraction(const sim::World& world, int i,
                                      const Eigen::Isometry3d& world_from_camera,
                                      const geometry::CameraModel& fpv, int grid,
                                      double band = 0.0);

// ---- 7. Everything for one trial
// -----------------------------------------------------------------
struct TrialMetrics {
  std::optional<double> success_rate;
  int passed = 0, resolved = 0, total = 0;
  std::optional<double> finish_time_s;
  std::optional<double> topological_stability;
  int switches = 0;  // sum_i (N_switch)_i
  std::vector<int> switches_per_element;
  int collisions = 0;
  std::optional<double> min_clearance_m;
  std::string min_clearance_id;  // the primitive at the minimum ("" none)
  std::optional<double> mean_speed, speed_std, mean_desired_speed, speed_error_rms;
  double max_speed = 0.0;
  std::vector<std::optional<double>> first_seen_m;  // per surprise obstacle, world index order
  std::vector<std::string> first_seen_ids;          // their ids, alongside
  CourseResult course;                              // the per-element detail
};
TrialMetrics computeMetrics(const sim::Scenario& scenario, const Trace& trace,
                            const geometry::CameraModel& fpv, const MetricsConfig& config = {});

}  // namespace gpa::eval
