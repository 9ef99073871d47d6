#include "hardware/sim/renderer.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

namespace gpa::sim {
namespace {

// Runs rows [0, height) on `threads` threads, interleaved (thread k takes rows k, k + n, ...), so
// the expensive rows (sky, far surfaces) spread evenly; the caller's thread takes k = 0.
template <typename RowFn>
void forEachRow(int height, int threads, RowFn&& row) {
  const int n = std::clamp(threads, 1, 16);
  if (n == 1) {
    for (int v = 0; v < height; ++v) row(v);
    return;
  }
  std::vector<std::thread> workers;
  for (int k = 1; k < n; ++k) {
    workers.emplace_back([&, k] {
      for (int v = k; v < height; v += n) row(v);
    });
  }
  for (int v = 0; v < height; v += n) row(v);
  for (std::thread& w : workers) w.join();
}

// A stateless hash to per-pixel uniform numbers (splitmix64): the noise does not depend on the
// order rows are rendered in.
inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
inline double uniform01(std::uint64_t x) {
  return (static_cast<double>(mix(x) >> 11) + 0.5) * 0x1.0p-53;
}

// |g - round(g)| without the libm call (no SSE4.1 rounding in the portable build).
inline float offInteger(float g) {
  if (!(std::abs(g) < 1e9f)) return std::abs(g - std::round(g));
  return std::abs(g -
                  static_cast<float>(static_cast<std::int64_t>(g < 0.0f ? g - 0.5f : g + 0.5f)));
}

// The noise's Box-Muller transform through std::log and std::cos costs a sixth of the frame pair;
// the functions below give the same values to a few ulp in a fraction of the time.
// Taylor coefficients (-1)^i / (2i + odd)! of cos (odd = 0) and of sin(a) / a (odd = 1).
constexpr auto kTaylor = [](int odd) {
  std::array<double, 9> c{};
  double f = 1.0;
  for (int i = 0; i < 9; ++i) {
    c[static_cast<std::size_t>(i)] = (i & 1 ? -1.0 : 1.0) / f;
    f *= (2 * i + 1 + odd) * (2 * i + 2 + odd);
  }
  return c;
};
constexpr std::array<double, 9> kCos = kTaylor(0), kSin = kTaylor(1);
// The polynomial sum c_i x^i of degree 8, by Estrin's scheme (a short dependency chain).
inline double poly8(const std::array<double, 9>& c, double x) {
  const double x2 = x * x, x4 = x2 * x2;
  return (c[0] + c[1] * x + x2 * (c[2] + c[3] * x)) +
         x4 * ((c[4] + c[5] * x + x2 * (c[6] + c[7] * x)) + x4 * c[8]);
}
// cos(2 pi u) for u in [0, 1], within a few ulp of std::cos: the nearest quarter turn splits off
// exactly, then the Taylor series of cos or sin on |angle| <= pi / 4 (truncated below 1e-17).
// Branch-free (both series, then a select and a sign by the quarter): the quarter is random.
inline double cos2pi(double u) {
  const int q = static_cast<int>(4.0 * u + 0.5);  // 0..4
  const double a = (4.0 * u - q) * (0.5 * std::numbers::pi), a2 = a * a;
  const double c = poly8(kCos, a2), s = a * poly8(kSin, a2);
  const std::uint64_t odd = 0 - static_cast<std::uint64_t>(q & 1);
  const double r = std::bit_cast<double>((std::bit_cast<std::uint64_t>(s) & odd) |
                                         (std::bit_cast<std::uint64_t>(c) & ~odd));
  static constexpr double kSign[5] = {1.0, -1.0, -1.0, 1.0, 1.0};  // cos(pi/2 + a) = -sin a, ...
  return kSign[q] * r;
}
// 2 / (2i + 1): log m = s * sum_i c_i s^(2i) with s = (m - 1) / (m + 1).
constexpr std::array<double, 9> kAtanh = [] {
  std::array<double, 9> c{};
  for (int i = 0; i < 9; ++i) c[static_cast<std::size_t>(i)] = 2.0 / (2 * i + 1);
  return c;
}();
// log u for normal positive finite u, within a few ulp of std::log: u = m 2^e with m in
// [sqrt(1/2), sqrt(2)), then the atanh series (|s| <= 0.172, truncated near 1e-15 relative).
inline double logPositive(double u) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(u);
  int e = static_cast<int>(bits >> 52) - 1023;
  double m = std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);
  const int big = m > std::numbers::sqrt2;  // (no branch: it is a coin toss per pixel)
  static constexpr double kScale[2] = {1.0, 0.5};
  m *= kScale[big];
  e += big;
  const double s = (m - 1.0) / (m + 1.0);
  return e * std::numbers::ln2 + s * poly8(kAtanh, s * s);
}

}  // namespace

geometry::DepthImage renderDepth(const World& world, const geometry::CameraModel& camera,
                                 const geometry::Pose& pose, const DepthNoise& noise,
                                 std::uint64_t seed, const RenderConfig& config) {
  const auto& k = camera.intrinsics;
  geometry::DepthImage image(k.width, k.height);
  const Eigen::Isometry3d world_from_camera = pose.worldFromBody() * camera.body_from_camera;
  const Eigen::Matrix3d R = world_from_camera.linear();
  const Eigen::Vector3d origin = world_from_camera.translation();
  const bool noisy = noise.sigma_1m > 0.0 || noise.dropout > 0.0;
  // The longest pixel ray (a corner's) bounds the ranges the frame asks for.
  double n_max = 1.0;
  for (double u : {0.0, k.width - 1.0})
    for (double v : {0.0, k.height - 1.0})
      n_max = std::max(n_max, Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).norm());
  // The caller's thread keeps the view's storage from frame to frame (the workers share it
  // through the reference: the thread_local itself would name each worker's own).
  thread_local ViewRays view;
  view.build(world, origin, R, k, noise.max_range * n_max * (1.0 + 1e-9));
  const ViewRays& rays = view;
  forEachRow(k.height, config.threads, [&](int v) {
    // Two passes over the row: the rays, then the noise (apart, each loop runs faster).
    thread_local std::vector<double> row;
    row.resize(static_cast<std::size_t>(k.width));
    for (int u = 0; u < k.width; ++u) {
      // The pixel's ray has unit optical-axis component in the camera, length n: the metres
      // along it divided by n are the depth (the range limits apply to the depth).
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const double n = d.norm();
      const RayHit hit = rays.raycast(d, noise.max_range * n);  // (normalised there)
      row[static_cast<std::size_t>(u)] =
          hit.hit && hit.range >= noise.min_range * n ? hit.range / n : 0.0;
    }
    for (int u = 0; u < k.width; ++u) {
      double depth = row[static_cast<std::size_t>(u)];
      if (noisy && depth > 0.0) {
        const std::uint64_t key = seed * 0x100000001b3ull + static_cast<std::uint64_t>(v) * 65536u +
                                  static_cast<std::uint64_t>(u);
        if (noise.dropout > 0.0 && uniform01(key * 2) < noise.dropout) {
          depth = 0.0;
        } else if (noise.sigma_1m > 0.0) {
          // Box-Muller from two per-pixel uniforms
          const double g = std::sqrt(-2.0 * logPositive(uniform01(key * 2 + 1))) *
                           cos2pi(uniform01(key * 2 + 7));
          depth += noise.sigma_1m * depth * depth * g;
          if (depth < noise.min_range) depth = 0.0;
        }
      }
      image.at(u, v) = static_cast<float>(depth);
    }
  });
  return image;
}

link::RgbImage renderFpv(const World& world, const geometry::CameraModel& camera,
                         const geometry::Pose& pose, const FpvStyle& style,
                         const RenderConfig& config) {
  const auto& k = camera.intrinsics;
  link::RgbImage image;
  image.width = k.width;
  image.height = k.height;
  image.rgb.assign(static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height) * 3u, 0);
  const Eigen::Isometry3d world_from_camera = pose.worldFromBody() * camera.body_from_camera;
  const Eigen::Matrix3d R = world_from_camera.linear();
  const Eigen::Vector3d origin = world_from_camera.translation();
  const Eigen::Vector3f light = style.light_direction.normalized();
  thread_local ViewRays view;  // (as in renderDepth)
  view.build(world, origin, R, k, style.max_range);
  const ViewRays& rays = view;
  // Linear [0, 1] to 8-bit with gamma 1/2.2, through a table of 4096 steps.
  static const std::vector<std::uint8_t> kGamma = [] {
    std::vector<std::uint8_t> t(4096);
    for (std::size_t i = 0; i < t.size(); ++i) {
      t[i] = static_cast<std::uint8_t>(
          std::lround(255.0 * std::pow(static_cast<double>(i) / 4095.0, 1.0 / 2.2)));
    }
    return t;
  }();
  auto store = [&](int u, int v, const Eigen::Vector3f& c) {
    std::uint8_t* px =
        image.rgb.data() + (static_cast<std::size_t>(v) * static_cast<std::size_t>(k.width) +
                            static_cast<std::size_t>(u)) *
                               3u;
    for (int i = 0; i < 3; ++i)
      px[i] = kGamma[static_cast<std::size_t>(std::clamp(c(i), 0.0f, 1.0f) * 4095.0f + 0.5f)];
  };
  forEachRow(k.height, config.threads, [&](int v) {
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = R * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
      const RayHit hit = rays.raycast(d, style.max_range);  // (normalised there)
      if (!hit.hit) {
        const float up = static_cast<float>(std::clamp(d.z() / d.norm(), 0.0, 1.0));
        store(u, v, style.sky_horizon + (style.sky_zenith - style.sky_horizon) * std::sqrt(up));
        continue;
      }
      const Primitive& prim = world.primitive(hit.primitive);
      Eigen::Vector3f albedo = prim.color;
      if (prim.kind() == PrimitiveKind::kFloor && hit.normal.z() > 0.5) {
        // the ground grid: darker lines every grid_spacing metres
        const float gx = static_cast<float>(hit.point.x()) / style.grid_spacing,
                    gy = static_cast<float>(hit.point.y()) / style.grid_spacing;
        const float fx = offInteger(gx) * style.grid_spacing,
                    fy = offInteger(gy) * style.grid_spacing;
        if (std::min(fx, fy) < 0.5f * style.grid_line_width) albedo *= 0.55f;
      }
      const float lambert = std::max(0.0f, hit.normal.cast<float>().dot(light));
      Eigen::Vector3f c = albedo * (style.ambient + (1.0f - style.ambient) * lambert);
      // haze toward the horizon's colour with distance
      const float h =
          static_cast<float>(hit.range) / (static_cast<float>(hit.range) + style.haze_distance);
      c = c * (1.0f - h) + style.sky_horizon * h;
      store(u, v, c);
    }
  });
  return image;
}

}  // namespace gpa::sim
