#include "planner/intent/topological_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace gpa::intent {
std::string validate(const TopologicalPathConfig& c) {
  if (!(std::isfinite(c.min_depth) && c.min_depth >= 0.0)) return "min_depth: must not be negative";
  if (!(std::isfinite(c.max_depth) && c.max_depth > c.min_depth))
    return "max_depth: must exceed min_depth";
  if (c.pixel_stride < 1 || c.pixel_stride > 16) return "pixel_stride: must lie in [1, 16]";
  if (!(std::isfinite(c.eps) && c.eps > 0.0)) return "eps: must be positive";
  if (c.min_points < 1 || c.min_points > 100000) return "min_points: must lie in [1, 100000]";
  if (!(std::isfinite(c.min_cluster_area) && c.min_cluster_area >= 0.0))
    return "min_cluster_area: must not be negative";
  if (c.ground_height && !std::isfinite(*c.ground_height))
    return "ground_height: not a finite number";
  if (!(std::isfinite(c.min_waypoint_spacing) && c.min_waypoint_spacing > 0.0)) {
    return "min_waypoint_spacing: must be positive";
  }
  return {};
}

const char* toString(ClusterRole role) {
  switch (role) {
    case ClusterRole::kHit:
      return "hit";
    case ClusterRole::kMargin1:
      return "margin1";
    case ClusterRole::kMargin2:
      return "margin2";
  }
  return "unknown";
}

TopologicalPathGenerator::TopologicalPathGenerator(const TopologicalPathConfig& config)
    : config_(config) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("topological path config: " + e);
}

void TopologicalPathGenerator::prepare(const geometry::DepthImage& depth,
                                       const geometry::CameraModel& camera,
                                       const geometry::Pose& pose) {
  const int s = config_.pixel_stride;
  const int gw = (depth.width + s - 1) / s, gh = (depth.height + s - 1) / s;
  const int pw = gw + 2, ph = gh + 2;
  const auto n = static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph);
  const float kNaN = std::numeric_limits<float>::quiet_NaN();
  if (gw != grid_w_ || gh != grid_h_) {
    grid_w_ = gw;
    grid_h_ = gh;
    padded_w_ = pw;
    z_.assign(n, kNaN);
    core_.assign(n, 0);
    clustered_.resize(n);
  }
  std::fill(clustered_.begin(), clustered_.end(), std::uint8_t{0});
  const auto& k = camera.intrinsics;
  ray_x_.assign(static_cast<std::size_t>(pw), 0.0f);
  ray_y_.assign(static_cast<std::size_t>(ph), 0.0f);
  for (int u = 0; u < gw; ++u)
    ray_x_[static_cast<std::size_t>(u + 1)] = static_cast<float>((u * s - k.cx) / k.fx);
  for (int v = 0; v < gh; ++v)
    ray_y_[static_cast<std::size_t>(v + 1)] = static_cast<float>((v * s - k.cy) / k.fy);
  world_from_camera_ = pose.worldFromBody() * camera.body_from_camera;
  fx_ = k.fx;
  fy_ = k.fy;
  // The samples: a point where the depth lies in the perception range and (with ground removal)
  // above the ground, NaN elsewhere.
  const Eigen::Vector3f ground_row = world_from_camera_.linear().row(2).transpose().cast<float>();
  const float ground_z0 = static_cast<float>(world_from_camera_.translation().z());
  const bool ground = config_.ground_height.has_value();
  const float ground_height = ground ? static_cast<float>(*config_.ground_height) : 0.0f;
  const float lo = static_cast<float>(config_.min_depth),
              hi = static_cast<float>(config_.max_depth);
  const float gx = ground_row.x(), gy = ground_row.y(), gz = ground_row.z();
  const float* RX = ray_x_.data() + 1;
  for (int v = 0; v < gh; ++v) {
    const float* drow = depth.depth.data() + static_cast<std::size_t>(v) *
                                                 static_cast<std::size_t>(s) *
                                                 static_cast<std::size_t>(depth.width);
    float* zs = z_.data() + static_cast<std::size_t>(v + 1) * static_cast<std::size_t>(pw) + 1;
    const float ry = ray_y_[static_cast<std::size_t>(v + 1)];
    for (int u = 0; u < gw; ++u) {
      const float d = drow[static_cast<std::size_t>(u) * static_cast<std::size_t>(s)];
      // Branch-free (depth noise makes these unpredictable); NaN fails every comparison.
      bool ok = (d >= lo) & (d <= hi);
      if (ground) ok = ok & (gx * RX[u] * d + gy * ry * d + gz * d + ground_z0 >= ground_height);
      zs[u] = ok ? d : kNaN;
    }
  }
  // The obstacle points in the camera frame (x = z (u - cx) / fx, y = z (v - cy) / fy), and DBSCAN
  // on them with the eps-ball in 3-D.
  points_x_.clear();
  points_y_.clear();
  points_z_.clear();
  point_sample_.clear();
  point_of_sample_.assign(n, -1);
  for (int v = 1; v <= gh; ++v) {
    for (int u = 1; u <= gw; ++u) {
      const std::size_t i =
          static_cast<std::size_t>(v) * static_cast<std::size_t>(pw) + static_cast<std::size_t>(u);
      const float d = z_[i];
      if (!(d == d)) continue;
      point_of_sample_[i] = static_cast<std::int32_t>(points_z_.size());
      point_sample_.push_back(static_cast<std::int32_t>(i));
      points_x_.push_back(ray_x_[static_cast<std::size_t>(u)] * d);
      points_y_.push_back(ray_y_[static_cast<std::size_t>(v)] * d);
      points_z_.push_back(d);
    }
  }
  dbscan_.run(points_x_.data(), points_y_.data(), points_z_.data(),
              static_cast<int>(points_z_.size()), config_.eps, config_.min_points);
  std::fill(core_.begin(), core_.end(), std::uint8_t{0});
  for (std::size_t k = 0; k < point_sample_.size(); ++k)
    core_[static_cast<std::size_t>(point_sample_[k])] = dbscan_.core(static_cast<int>(k)) ? 1 : 0;
}

void TopologicalPathGenerator::cluster(int anchor, Cluster& out) {
  const int s = config_.pixel_stride, pw = padded_w_;
  double sx = 0.0, sy = 0.0, sz = 0.0, sz2 = 0.0;
  int count = 0, u0 = grid_w_ + 2, v0 = grid_h_ + 2, u1 = -1, v1 = -1;
  auto claim = [&](int point) {
    const int i = point_sample_[static_cast<std::size_t>(point)];
    clustered_[static_cast<std::size_t>(i)] = 1;
    const int u = i % pw, v = i / pw;
    const double z = points_z_[static_cast<std::size_t>(point)];
    sx += points_x_[static_cast<std::size_t>(point)];
    sy += points_y_[static_cast<std::size_t>(point)];
    sz += z;
    sz2 += z * z;
    ++count;
    u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
  };
  // The anchor's cluster: its core points (none is claimed yet: a core point has one cluster), and
  // the border points no cluster found earlier has claimed (DBSCAN's order: the search's).
  const int k = dbscan_.label(point_of_sample_[static_cast<std::size_t>(anchor)]);
  for (const int p : dbscan_.corePoints(k)) claim(p);
  for (const int p : dbscan_.borderPoints(k)) {
    if (!clustered_[static_cast<std::size_t>(point_sample_[static_cast<std::size_t>(p)])]) claim(p);
  }
  out.points = count;
  out.area = sz2 * static_cast<double>(s) * s / (fx_ * fy_);  // each sample covers (s z / f)^2
  out.center = world_from_camera_ * (Eigen::Vector3d(sx, sy, sz) / count);
  out.bbox =
      Eigen::Vector4i((u0 - 1) * s, (v0 - 1) * s, (u1 - 1) * s + s - 1, (v1 - 1) * s + s - 1);
}

const TopologyClusters& TopologicalPathGenerator::generate(
    const geometry::DepthImage& depth, const geometry::CameraModel& depth_camera,
    const geometry::Pose& pose, const Eigen::Vector2d& g_D) {
  const auto& k = depth_camera.intrinsics;
  if (depth.width != k.width || depth.height != k.height ||
      depth.depth.size() !=
          static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height)) {
    throw std::invalid_argument("depth image is " + std::to_string(depth.width) + " x " +
                                std::to_string(depth.height) + ", the depth camera is " +
                                std::to_string(k.width) + " x " + std::to_string(k.height));
  }
  if (!g_D.allFinite() || !depth_camera.inImage(g_D))
    throw std::invalid_argument("g_D: outside the depth image");
  prepare(depth, depth_camera, pose);
  result_ = {};
  const int W = k.width, H = k.height;
  // The bounding-box test in image space, on the pixels the member samples stand for.
  auto contains = [&](const Eigen::Vector4i& b) {
    return g_D.x() >= b(0) - 0.5 && g_D.x() <= std::min(b(2), W - 1) + 0.5 &&
           g_D.y() >= b(1) - 0.5 && g_D.y() <= std::min(b(3), H - 1) + 0.5;
  };
  const int s = config_.pixel_stride;
  const int seed_u = std::clamp(static_cast<int>(std::lround(g_D.x() / s)), 0, grid_w_ - 1);
  const int seed_v = std::clamp(static_cast<int>(std::lround(g_D.y() / s)), 0, grid_h_ - 1);
  std::optional<Eigen::Vector4i> margin1_box;
  // Algorithm 1's loop body at an in-range, unclustered core sample i; returns true when the
  // search stops (c_m2 found). (A non-core anchor is DBSCAN noise: no cluster grows from it, and a
  // later cluster may still claim it as a border point.)
  auto anchor = [&](int i) {
    ++result_.dbscan_runs;
    Cluster c_temp;
    cluster(i, c_temp);
    if (c_temp.area < config_.min_cluster_area) return false;
    if (contains(c_temp.bbox)) {
      c_temp.role = ClusterRole::kHit;  // c^i: the gaze falls inside its box
      result_.clusters.push_back(c_temp);
      return false;
    }
    if (!margin1_box) {
      c_temp.role = ClusterRole::kMargin1;  // c_m1, enqueued at once as the paper does
      margin1_box = c_temp.bbox;
      result_.clusters.push_back(c_temp);
      return false;
    }
    // M = Merge(c_m1, c_temp): the union of the two boxes.
    const Eigen::Vector4i& b = *margin1_box;
    const Eigen::Vector4i m(std::min(b(0), c_temp.bbox(0)), std::min(b(1), c_temp.bbox(1)),
                            std::max(b(2), c_temp.bbox(2)), std::max(b(3), c_temp.bbox(3)));
    if (!contains(m)) return false;
    c_temp.role = ClusterRole::kMargin2;
    result_.clusters.push_back(c_temp);
    result_.found_margin2 = true;
    return true;
  };
  // The BFS. On the unobstructed 8-connected grid a breadth-first search from the seed dequeues
  // the samples in square rings of growing Chebyshev distance, so the rings are walked directly:
  // the same visiting order (up to ties within a ring), with no queue and no visited mask.
  // The scan of n samples from padded index i0 in steps of `step`: counts the visits and runs the
  // loop body where it applies; true when the search stopped there.
  const std::uint8_t* C = core_.data();
  const std::uint8_t* L = clustered_.data();
  auto scan = [&](int i0, int step, int n) {
    for (int k = 0, i = i0; k < n; ++k, i += step) {
      if (C[i] && !L[i] && anchor(i)) {
        result_.visited += k + 1;
        return true;
      }
    }
    result_.visited += n;
    return false;
  };
  auto at = [&](int gu, int gv) { return (gv + 1) * padded_w_ + gu + 1; };
  const int max_ring = std::max({seed_u, grid_w_ - 1 - seed_u, seed_v, grid_h_ - 1 - seed_v});
  for (int r = 0; r <= max_ring; ++r) {
    const int ulo = std::max(0, seed_u - r), uhi = std::min(grid_w_ - 1, seed_u + r);
    const int row_n = uhi - ulo + 1;
    if (seed_v - r >= 0 && scan(at(ulo, seed_v - r), 1, row_n)) return result_;
    if (r > 0 && seed_v + r < grid_h_ && scan(at(ulo, seed_v + r), 1, row_n)) return result_;
    const int vlo = std::max(0, seed_v - r + 1), vhi = std::min(grid_h_ - 1, seed_v + r - 1);
    if (r > 0 && vhi >= vlo) {
      if (seed_u - r >= 0 && scan(at(seed_u - r, vlo), padded_w_, vhi - vlo + 1)) return result_;
      if (seed_u + r < grid_w_ && scan(at(seed_u + r, vlo), padded_w_, vhi - vlo + 1))
        return result_;
    }
  }
  return result_;
}

TopologicalPath topologicalPath(const std::vector<Cluster>& clusters, const Eigen::Vector3d& start,
                                const Eigen::Vector3d& gaze_point,
                                const Eigen::Vector3d& local_target, double min_waypoint_spacing) {
  TopologicalPath out;
  out.path.push_back(start);
  const Eigen::Vector3d line = gaze_point - start;
  if (line.norm() > 1e-9) {
    const Eigen::Vector3d g = line.normalized();  // g_B
    const double t_target = g.dot(local_target - start);
    std::vector<double> ts;
    for (const Cluster& c : clusters) {
      const double t = g.dot(c.center - start);  // the centre projected onto g_B
      if (t >= min_waypoint_spacing && t <= t_target - min_waypoint_spacing) ts.push_back(t);
    }
    std::sort(ts.begin(), ts.end());
    // Merge runs of waypoints closer than the spacing into their mean.
    for (std::size_t i = 0; i < ts.size();) {
      std::size_t j = i;
      double sum = 0.0;
      while (j < ts.size() && ts[j] - ts[i] < min_waypoint_spacing) sum += ts[j++];
      out.waypoints.push_back(start + (sum / static_cast<double>(j - i)) * g);
      i = j;
    }
  }
  out.path.insert(out.path.end(), out.waypoints.begin(), out.waypoints.end());
  out.path.push_back(local_target);
  return out;
}

}  // namespace gpa::intent
