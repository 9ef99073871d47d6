#include "server/onboard/record/metrics.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <variant>

namespace gpa::eval {
namespace {

using Eigen::Vector3d;

// The centre of a course element's opening (rings and gates; passes() throws for the rest).
Vector3d elementCenter(const sim::World& world, int i) {
  const sim::Shape& s = world.primitive(i).shape;
  if (const auto* r = std::get_if<sim::Ring>(&s)) return r->center;
  if (const auto* g = std::get_if<sim::Gate>(&s)) return g->center;
  std::string what = "metrics: course element '";  // in steps: GCC 12's false -Wrestrict
  what += world.primitive(i).id;
  what += "' is not a ring or a gate";
  throw std::invalid_argument(what);
}

// A forward crossing of element i's plane near enough its centre to be an attempt at it.
bool attempt(const sim::Pass& p, const Vector3d& center, double radius) {
  return p.direction == 1 && (p.point - center).norm() <= radius;
}

void check(const MetricsConfig& config) {
  if (std::string e = validate(config); !e.empty())
    throw std::invalid_argument(e.insert(0, "metrics: "));
}

}  // namespace

std::string validate(const MetricsConfig& c) {
  if (!(c.drone_radius >= 0.0) || !std::isfinite(c.drone_radius))
    return "drone_radius: must be >= 0";
  if (!(c.pass_search_radius > 0.0)) return "pass_search_radius: must be positive";
  if (!(std::isfinite(c.visibility_band) && c.visibility_band >= 0.0))
    return "visibility_band: must not be negative";
  if (!(c.fully_visible_fraction > 0.0 && c.fully_visible_fraction <= 1.0))
    return "fully_visible_fraction: must be in (0, 1]";
  if (c.visibility_grid < 1) return "visibility_grid: must be >= 1";
  if (!(c.cruise_fraction >= 0.0 && c.cruise_fraction <= 1.0))
    return "cruise_fraction: must be in [0, 1]";
  return "";
}

CourseResult course(const sim::World& world, const std::vector<int>& course,
                    const std::vector<TraceSample>& samples, const MetricsConfig& config) {
  check(config);
  const std::size_t n = course.size();
  CourseResult r;
  r.total = static_cast<int>(n);
  r.elements.resize(n);
  std::vector<Vector3d> centers(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.elements[i].primitive = course[i];
    centers[i] = elementCenter(world, course[i]);
  }
  const double t0 = samples.empty() ? 0.0 : samples.front().t;
  std::size_t cur = 0;
  for (std::size_t k = 1; k < samples.size() && cur < n; ++k) {
    const Vector3d &A = samples[k - 1].position, &B = samples[k].position;
    Vector3d a = A;  // the rest of the segment after a crossing in it
    while (cur < n) {
      const sim::Pass p = world.passes(course[cur], a, B);
      if (!attempt(p, centers[cur], config.pass_search_radius)) break;
      ElementResult& e = r.elements[cur];
      const double len2 = (B - A).squaredNorm();  // > 0: a crossing needs distinct ends
      const double f = std::clamp((p.point - A).dot(B - A) / len2, 0.0, 1.0);
      e.resolved = true;
      e.success = p.through;
      e.time = samples[k - 1].t + f * (samples[k].t - samples[k - 1].t) - t0;
      e.sample = static_cast<int>(k);
      e.clearance = p.clearance;
      e.point = p.point;
      ++r.resolved;
      r.passed += p.through ? 1 : 0;
      a = p.point;
      ++cur;
    }
  }
  if (n > 0) r.success_rate = static_cast<double>(r.passed) / static_cast<double>(n);
  return r;
}

std::optional<double> finishTime(const CourseResult& course, const std::optional<sim::Goal>& goal,
                                 const std::vector<TraceSample>& samples) {
  if (!course.complete() || samples.empty()) return std::nullopt;
  if (!goal) {
    if (course.elements.empty()) return std::nullopt;
    return course.elements.back().time;
  }
  const std::size_t from =
      course.elements.empty() ? 0 : static_cast<std::size_t>(course.elements.back().sample);
  for (std::size_t k = from; k < samples.size(); ++k)
    if ((samples[k].position - goal->position).norm() <= goal->radius)
      return samples[k].t - samples.front().t;
  return std::nullopt;
}

StabilityResult topologicalStability(const sim::World& world, const std::vector<int>& course,
                                     const std::vector<PlannedPath>& plans,
                                     const MetricsConfig& config) {
  check(config);
  const std::size_t n = course.size();
  StabilityResult r;
  r.switches.assign(n, 0);
  std::vector<Vector3d> centers(n);
  for (std::size_t i = 0; i < n; ++i) centers[i] = elementCenter(world, course[i]);
  enum class Topo { kUndetermined, kConsistent, kInconsistent };
  std::vector<Topo> state(n, Topo::kUndetermined);
  for (const PlannedPath& plan : plans) {
    if (plan.target < 0 || static_cast<std::size_t>(plan.target) >= n) continue;
    const auto i = static_cast<std::size_t>(plan.target);
    Topo verdict = Topo::kUndetermined;
    for (std::size_t j = 1; j < plan.points.size(); ++j) {
      const sim::Pass p = world.passes(course[i], plan.points[j - 1], plan.points[j]);
      if (!attempt(p, centers[i], config.pass_search_radius)) continue;
      verdict = p.through ? Topo::kConsistent : Topo::kInconsistent;
      break;
    }
    if (verdict == Topo::kUndetermined) continue;  // says nothing about the topology yet
    if (verdict == Topo::kInconsistent && state[i] != Topo::kInconsistent) ++r.switches[i];
    state[i] = verdict;
  }
  for (int s : r.switches) r.total += s;
  if (r.total > 0) r.stability = static_cast<double>(n) / r.total;
  return r;
}

CollisionResult collisions(const sim::World& world, const std::vector<TraceSample>& samples,
                           const MetricsConfig& config) {
  check(config);
  CollisionResult r;
  bool contact = false;
  for (const TraceSample& s : samples) {
    const sim::WorldDistance d = world.signedDistance(s.position);
    const double clearance = d.distance - config.drone_radius;
    if (!r.min_clearance || clearance < *r.min_clearance) {
      r.min_clearance = clearance;
      r.min_primitive = d.primitive;
      r.min_time = s.t - samples.front().t;
    }
    const bool now = d.distance < config.drone_radius;
    if (now && !contact) ++r.episodes;
    contact = now;
  }
  return r;
}

SpeedResult speed(const std::vector<TraceSample>& samples, const MetricsConfig& config) {
  check(config);
  SpeedResult r;
  std::size_t start = samples.size();
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TraceSample& s = samples[k];
    r.max = std::max(r.max, s.velocity.norm());
    if (start == samples.size() && s.flying && s.desired_speed > 0.0 &&
        s.velocity.norm() >= config.cruise_fraction * s.desired_speed)
      start = k;
  }
  double sum = 0.0, desired = 0.0;
  int count = 0;
  for (std::size_t k = start; k < samples.size(); ++k)
    if (samples[k].flying) {
      sum += samples[k].velocity.norm();
      desired += samples[k].desired_speed;
      ++count;
    }
  if (count == 0) return r;
  const double mean = sum / count;
  double var = 0.0, error = 0.0;  // two passes: no cancellation at a constant speed
  for (std::size_t k = start; k < samples.size(); ++k)
    if (samples[k].flying) {
      var += std::pow(samples[k].velocity.norm() - mean, 2);
      error += std::pow(samples[k].velocity.norm() - samples[k].desired_speed, 2);
    }
  r.mean = mean;
  r.stddev = std::sqrt(var / count);
  r.mean_desired = desired / count;
  r.rms_error = std::sqrt(error / count);
  r.cruise_samples = count;
  r.cruise_start = samples[start].t - samples.front().t;
  return r;
}

namespace {

// The grid rays of visibleFraction: how many hit primitive i alone and how many of those reach it
// first. Stops early (nullopt) once more than max_blocked rays are blocked, or when a corner of the
// bounds does not project into the image.
struct RayCount {
  int hits = 0, first = 0;
};
std::optional<RayCount> gridRays(const sim::World& world, int i,
                                 const Eigen::Isometry3d& world_from_camera,
                                 const geometry::CameraModel& fpv, int grid, double max_blocked,
                                 double band) {
  sim::Aabb b = world.primitiveBounds(i);
  const Eigen::Isometry3d camera_from_world = world_from_camera.inverse(Eigen::Isometry);
  const Vector3d origin = world_from_camera.translation();
  if (band > 0.0) {  // the part of the obstacle within the band about the camera's height
    b.min.z() = std::max(b.min.z(), origin.z() - band);
    b.max.z() = std::min(b.max.z(), origin.z() + band);
    if (!(b.max.z() > b.min.z())) return std::nullopt;
  }
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  double max_range = 0.0;
  for (int c = 0; c < 8; ++c) {
    const Vector3d corner((c & 1) ? b.max.x() : b.min.x(), (c & 2) ? b.max.y() : b.min.y(),
                          (c & 4) ? b.max.z() : b.min.z());
    Eigen::Vector2d px;
    if (!fpv.project(camera_from_world * corner, px) || !fpv.inImage(px)) return std::nullopt;
    lo = lo.cwiseMin(px);
    hi = hi.cwiseMax(px);
    max_range = std::max(max_range, (corner - origin).norm());
  }
  max_range += 1.0;
  RayCount n;
  for (int row = 0; row < grid; ++row)
    for (int col = 0; col < grid; ++col) {
      const double u = lo.x() + (col + 0.5) / grid * (hi.x() - lo.x());
      const double v = lo.y() + (row + 0.5) / grid * (hi.y() - lo.y());
      const Vector3d dir = (world_from_camera.linear() * fpv.backProject(u, v, 1.0)).normalized();
      const sim::RayHit alone = world.primitiveRaycast(i, origin, dir, max_range);
      if (!alone.hit) continue;  // the rectangle's corner cells may miss the shape
      ++n.hits;
      // Nothing nearer than the obstacle itself (a coincident surface within 1e-6 m counts as it).
      const sim::RayHit any = world.raycast(origin, dir, alone.range + 1e-3);
      if (!any.hit || any.primitive == i || any.range >= alone.range - 1e-6) {
        ++n.first;
      } else if (n.hits - n.first > max_blocked) {
        return std::nullopt;
      }
    }
  return n;
}

}  // namespace

std::optional<double> visibleFraction(const sim::World& world, int i,
                                      const Eigen::Isometry3d& world_from_camera,
                                      const geometry::CameraModel& fpv, int grid, double band) {
  const std::optional<RayCount> n =
      gridRays(world, i, world_from_camera, fpv, grid, grid * grid, band);
  if (!n || n->hits == 0) return std::nullopt;
  return static_cast<double>(n->first) / n->hits;
}

std::vector<FirstSeen> firstSeen(const sim::World& world, const std::vector<FpvView>& views,
                                 const geometry::CameraModel& fpv, const MetricsConfig& config) {
  check(config);
  std::vector<FirstSeen> out;
  for (int i = 0; i < world.size(); ++i)
    if (world.primitive(i).surprise)
      out.push_back({i, world.primitive(i).id, std::nullopt, std::nullopt});
  std::size_t unseen = out.size();
  for (const FpvView& view : views) {
    if (unseen == 0) break;
    const Eigen::Isometry3d world_from_camera = view.pose.worldFromBody() * fpv.body_from_camera;
    for (FirstSeen& f : out) {
      if (f.distance) continue;
      // first / hits >= fraction needs blocked <= (1 - fraction) hits <= (1 - fraction) grid^2.
      const int g = config.visibility_grid;
      const std::optional<RayCount> n =
          gridRays(world, f.primitive, world_from_camera, fpv, g,
                   (1.0 - config.fully_visible_fraction) * g * g, config.visibility_band);
      if (!n || n->hits == 0 ||
          static_cast<double>(n->first) / n->hits < config.fully_visible_fraction)
        continue;
      f.distance = world.primitiveDistance(f.primitive, world_from_camera.translation()).distance;
      f.time = view.t - views.front().t;
      --unseen;
    }
  }
  return out;
}

TrialMetrics computeMetrics(const sim::Scenario& scenario, const Trace& trace,
                            const geometry::CameraModel& fpv, const MetricsConfig& config) {
  check(config);
  const sim::World& world = scenario.world;
  TrialMetrics m;
  m.course = course(world, scenario.course, trace.samples, config);
  m.success_rate = m.course.success_rate;
  m.passed = m.course.passed;
  m.resolved = m.course.resolved;
  m.total = m.course.total;
  m.finish_time_s = finishTime(m.course, scenario.task.goal, trace.samples);

  const StabilityResult ts = topologicalStability(world, scenario.course, trace.plans, config);
  m.topological_stability = ts.stability;
  m.switches = ts.total;
  m.switches_per_element = ts.switches;

  const CollisionResult c = collisions(world, trace.samples, config);
  m.collisions = c.episodes;
  m.min_clearance_m = c.min_clearance;
  if (c.min_primitive >= 0) m.min_clearance_id = world.primitive(c.min_primitive).id;

  const SpeedResult s = speed(trace.samples, config);
  m.mean_speed = s.mean;
  m.speed_std = s.stddev;
  m.mean_desired_speed = s.mean_desired;
  m.speed_error_rms = s.rms_error;
  m.max_speed = s.max;

  for (const FirstSeen& f : firstSeen(world, trace.views, fpv, config)) {
    m.first_seen_m.push_back(f.distance);
    m.first_seen_ids.push_back(f.id);
  }
  return m;
}

}  // namespace gpa::eval
