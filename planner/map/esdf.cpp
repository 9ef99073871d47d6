// The ESDF, hand-written: the exact separable Euclidean distance transform of Felzenszwalb and
// Huttenlocher, "Distance Transforms of Sampled Functions" (Theory of Computing 8, 2012), run
// for both signs (squared distance to the nearest occupied voxel, "pos", and to the nearest free
// voxel, "neg") and combined into the signed field of esdf.hpp.
//
// Passes, all on exact integer squared distances in voxel units; split into shares (Workers) the
// slabs (passes 1-2) and then the column blocks (passes 3-4) are dealt out in turn, each share with
// its own line scratch (every line is transformed exactly, so the field does not depend on it):
//   1. y, per z-slab: a forward and a backward scan give the 1-D distance along y to the nearest
//      site (binary input needs no envelope); rows of x are the inner loop, so it vectorises.
//   2. x, per row of the slab while it is in cache: the 1-D transform d(q) = min_v f(v) + (q -
//   v)^2.
//   3. z, per column (stride nx ny), 32 neighbouring columns at a time (they share cache lines);
//   4. per slab, metres and sign: free r sqrt(pos), occupied r - r sqrt(neg) (whole slabs at a
//      time measured a little faster than each column block's 32 x nz while in cache).
// The 1-D transform is FH's lower envelope of parabolas (Sec. 2.1, Algorithm 1), its boundaries
// compared as fractions in 64-bit integers, so exact for any box. A vectorised search, whose
// cost grows with the distances it finds, runs first on each line and hands over to the
// envelope when they exceed 8 voxels: the occupied side of thin surfaces (a depth frame's
// shells) is then almost free, and cluttered or speckled space costs no more than open space.
// gpa-bench (BM_EsdfRefresh): the 100 x 100 x 40 window of surfaces in about 5.5 ms on a shared
// 2-core machine; voxels occupied at random, 0.1 % to 99 %, 3 to 6.5 ms.
#include "planner/map/esdf.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace gpa::map {
namespace {

// A 1-D distance standing for "no site on this line" after pass 1, and its square. With at most
// kMaxSide voxels a side every true squared distance plus q^2 stays far below kNoSite < 2^31.
constexpr std::int32_t kFar = 1 << 15;
constexpr std::int32_t kNoSite = kFar * kFar;
constexpr int kMaxSide = 8192;
constexpr int kMaxRho = 8;  // the search's reach, voxels

}  // namespace

// One line of n samples f[i * stride] (squared distances; kNoSite = no site) replaced in place by
// d(q) = min_v f(v) + (q - v)^2: FH Algorithm 1, sites with f = kNoSite left out of the envelope.
void Esdf::envelopeLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s) {
  Parabola* const e = s.envelope.data();  // parabolas 0..k-1 of the envelope; k is `top`
  int q = 0;
  while (q < n && f[q * stride] >= kNoSite) ++q;
  if (q == n) return;  // no site: the line stays kNoSite
  // the first parabola's boundary is -infinity: below any intersection num / den (den <= 2 n)
  Parabola top = {q, f[q * stride] + q * q, std::numeric_limits<std::int32_t>::min(), 1};
  int k = 0;
  for (++q; q < n; ++q) {
    const std::int32_t fq = f[q * stride];
    if (fq >= kNoSite) continue;
    const std::int32_t hq = fq + q * q;
    std::int32_t num, den;
    for (;;) {
      // intersection s = num / den of parabola q with the top one; pop it while s <= its boundary
      num = hq - top.h;
      den = 2 * (q - top.v);
      if (std::int64_t{num} * top.den > std::int64_t{top.num} * den) break;
      top = e[--k];
    }
    e[k++] = top;
    top = {q, hq, num, den};
  }
  e[k] = top;
  e[k + 1] = {0, 0, std::numeric_limits<std::int32_t>::max(), 1};  // a boundary right of every q
  // each sample from the parabola whose run holds it (the current one and the next boundary kept
  // in registers)
  const Parabola* p = e;
  std::int32_t v = p->v, h = p->h, next_num = p[1].num, next_den = p[1].den;
  for (q = 0; q < n; ++q) {
    while (next_num < std::int64_t{q} * next_den) {
      ++p;
      v = p->v;
      h = p->h;
      next_num = p[1].num;
      next_den = p[1].den;
    }
    f[q * stride] = h + q * (q - 2 * v);
  }
}

// The same transform, output-sensitive and vectorised, on a copy of the line padded with kNoSite:
// best = f, then for rho = 1, 2, ... every sample takes min(best, f(q - rho) + rho^2,
// f(q + rho) + rho^2), until rho^2 reaches the line's largest best (no sample farther away can
// lower any). Exact, and n operations per rho: cheap where the results are small (the occupied
// side of thin surfaces, cluttered space). A line with every f <= 1 is already final (any other
// parabola is >= 1 there). Gives up past kMaxRho, leaving the line untouched, and returns false.
bool Esdf::searchLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s) {
  std::int32_t* const g = s.padded.data() + kMaxRho;
  std::int32_t* const best = s.best.data();
  std::int32_t top = 0;
  for (int q = 0; q < n; ++q) {
    g[q] = best[q] = f[q * stride];
    top = std::max(top, g[q]);
  }
  if (top <= 1) return true;
  std::fill(g - kMaxRho, g, kNoSite);
  std::fill(g + n, g + n + kMaxRho, kNoSite);
  for (int rho = 1; rho * rho < top; ++rho) {
    if (rho > kMaxRho) return false;
    const std::int32_t r2 = rho * rho;
    top = 0;
    for (int q = 0; q < n; ++q) {
      best[q] = std::min(best[q], std::min(g[q - rho], g[q + rho]) + r2);
      top = std::max(top, best[q]);
    }
  }
  for (int q = 0; q < n; ++q) f[q * stride] = best[q];
  return true;
}

// Search first, the envelope when the search would go past kMaxRho; after a fallback the next
// lines of the same pass and sign go straight to the envelope, 8 of them, doubling (to 256) while
// the searches keep failing.
void Esdf::transformLine(std::int32_t* f, std::ptrdiff_t stride, int n, LineScratch& s,
                         Backoff& b) {
  if (b.wait > 0) {
    --b.wait;
  } else if (searchLine(f, stride, n, s)) {
    b.next = 8;
    return;
  } else {
    b.wait = b.next;
    b.next = std::min(2 * b.next, 256);
  }
  envelopeLine(f, stride, n, s);
}

void Esdf::compute(const BinaryOccupancy& occupancy, const Workers& workers) {
  box_ = occupancy.box;
  solid_below_ = occupancy.solid_below;
  solid_above_ = occupancy.solid_above;
  lower_ = box_.minCorner();
  upper_ = box_.maxCorner();
  inv_resolution_ = 1.0 / box_.resolution;
  last_centre_ = (box_.size.array() - 1).max(0).cast<double>();
  last_cell_ = (box_.size.array() - 2).max(0);
  const std::ptrdiff_t strides[3] = {1, box_.size.x(),
                                     std::ptrdiff_t{box_.size.x()} * box_.size.y()};
  for (int a = 0; a < 3; ++a) step_[a] = box_.size[a] > 1 ? strides[a] : 0;
  const std::size_t count = box_.count();
  assert(occupancy.occupied.size() == count);
  distance_.resize(count);
  if (count == 0) return;
  const double r = box_.resolution;
  std::size_t occupied = 0;
  const std::uint8_t* const occ = occupancy.occupied.data();
  for (std::size_t i = 0; i < count; ++i) occupied += occ[i] != 0;
  if (occupied == 0 || occupied == count) {
    const double d = occupied == 0 ? traj::kFreeSpaceDistance : r - traj::kFreeSpaceDistance;
    std::fill(distance_.begin(), distance_.end(), static_cast<float>(d));
    return;
  }

  const int nx = box_.size.x(), ny = box_.size.y(), nz = box_.size.z();
  assert(std::max({nx, ny, nz}) <= kMaxSide);
  const std::ptrdiff_t slab = std::ptrdiff_t{nx} * ny;
  squared_pos_.resize(count);
  squared_neg_.resize(count);
  const std::size_t longest = static_cast<std::size_t>(std::max({nx, ny, nz}));
  // No more shares than slabs (the column blocks are at least as many).
  const int n = workers.run ? std::clamp(workers.count, 1, std::min(16, nz)) : 1;
  auto onShares = [&](const std::function<void(int)>& work) {
    if (n == 1) {
      work(0);
    } else {
      workers.run(n, work);
    }
  };
  if (scratch_.size() < static_cast<std::size_t>(n)) scratch_.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    LineScratch& s = scratch_[static_cast<std::size_t>(k)];
    s.envelope.resize(longest + 1);
    s.padded.resize(longest + 2 * kMaxRho);
    s.best.resize(longest);
    for (Backoff& b : s.backoff) b = Backoff{};
  }
  // Passes 1-2 per slab, slabs dealt out in turn (the upper ones, often empty, spread evenly).
  onShares([&](int k) {
    for (int z = k; z < nz; z += n) slabPasses(occ, z, scratch_[static_cast<std::size_t>(k)]);
  });
  // Pass 3 (z): the 1-D transform of each column, 32 neighbouring columns at a time (their
  // samples share cache lines).
  constexpr std::ptrdiff_t kBlock = 32;
  onShares([&](int k) {
    LineScratch& s = scratch_[static_cast<std::size_t>(k)];
    for (std::ptrdiff_t i0 = k * kBlock; i0 < slab; i0 += n * kBlock) {
      const std::ptrdiff_t i1 = std::min(slab, i0 + kBlock);
      for (std::ptrdiff_t i = i0; i < i1; ++i) {
        transformLine(squared_pos_.data() + i, slab, nz, s, s.backoff[2]);
        transformLine(squared_neg_.data() + i, slab, nz, s, s.backoff[3]);
      }
    }
  });
  // Pass 4 over whole slabs (long vectorised runs), slabs dealt out in turn.
  onShares([&](int k) {
    for (int z = k; z < nz; z += n) finish(occ, z * slab, slab);
  });
}

// Passes 1 and 2 on slab z.
void Esdf::slabPasses(const std::uint8_t* occ, int z, LineScratch& s) {
  const int nx = box_.size.x(), ny = box_.size.y();
  const std::ptrdiff_t slab = std::ptrdiff_t{nx} * ny;
  std::int32_t* const P = squared_pos_.data() + z * slab;
  std::int32_t* const N = squared_neg_.data() + z * slab;
  const std::uint8_t* const O = occ + z * slab;
  // Pass 1 (y): 1-D distances forward, then backward, squaring each row once it is final;
  // branch-free (an all-ones mask where occupied) so that the rows vectorise.
  for (int x = 0; x < nx; ++x) {
    const std::int32_t m = -static_cast<std::int32_t>(O[x] != 0);
    P[x] = kFar & ~m;
    N[x] = kFar & m;
  }
  for (int y = 1; y < ny; ++y) {
    std::int32_t* const p = P + y * nx;
    std::int32_t* const n = N + y * nx;
    const std::uint8_t* const o = O + y * nx;
    for (int x = 0; x < nx; ++x) {
      const std::int32_t m = -static_cast<std::int32_t>(o[x] != 0);
      p[x] = std::min(p[x - nx] + 1, kFar) & ~m;
      n[x] = std::min(n[x - nx] + 1, kFar) & m;
    }
  }
  for (int y = ny - 2; y >= 0; --y) {
    std::int32_t* const p = P + y * nx;
    std::int32_t* const n = N + y * nx;
    for (int x = 0; x < nx; ++x) {
      p[x] = std::min(p[x], p[x + nx] + 1);
      n[x] = std::min(n[x], n[x + nx] + 1);
      p[x + nx] *= p[x + nx];
      n[x + nx] *= n[x + nx];
    }
  }
  for (int x = 0; x < nx; ++x) {
    P[x] *= P[x];
    N[x] *= N[x];
  }
  // Pass 2 (x): the 1-D transform of each contiguous row.
  for (int y = 0; y < ny; ++y) {
    transformLine(P + y * nx, 1, nx, s, s.backoff[0]);
    transformLine(N + y * nx, 1, nx, s, s.backoff[1]);
  }
}

// Pass 4 on voxels [begin, begin + n): metres and sign (esdf.hpp), free r sqrt(pos), occupied
// r - r sqrt(neg). The squared distance to the other class goes into squared_pos_, Eigen takes
// the (vectorised) roots, and the sign is applied without a branch (both forms exact).
void Esdf::finish(const std::uint8_t* occ, std::ptrdiff_t begin, std::ptrdiff_t n) {
  std::int32_t* const P = squared_pos_.data() + begin;
  const std::int32_t* const N = squared_neg_.data() + begin;
  const std::uint8_t* const O = occ + begin;
  float* const D = distance_.data() + begin;
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::int32_t m = -static_cast<std::int32_t>(O[i] != 0);
    P[i] = (P[i] & ~m) | (N[i] & m);
  }
  const float r = static_cast<float>(box_.resolution);
  Eigen::Map<Eigen::ArrayXf>(D, n) =
      r * Eigen::Map<const Eigen::ArrayXi>(P, n).cast<float>().sqrt();
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const std::int32_t o = O[i] != 0;
    D[i] = static_cast<float>(1 - 2 * o) * D[i] + static_cast<float>(o) * r;
  }
}

float Esdf::voxelDistance(const Eigen::Vector3i& global_index) const {
  assert(box_.contains(global_index));
  return distance_[box_.linear(global_index - box_.min_index)];
}

// Trilinear interpolation between voxel centres at a point c of the closed box, each coordinate
// clamped to the outermost centres (within half a voxel of a face the field is constant along
// that axis, and that gradient component is zero).
void Esdf::interpolate(const Eigen::Vector3d& c, double& value, Eigen::Vector3d& gradient) const {
  const Eigen::Array3d u = (c - lower_).array() * inv_resolution_ - 0.5;  // in voxel centres
  const Eigen::Array3d x = u.max(0.0).min(last_centre_);
  const Eigen::Array3i i = x.cast<int>().min(last_cell_);
  const Eigen::Array3d t = x - i.cast<double>();
  const Eigen::Array3d live =
      (u > 0.0 && u < last_centre_).select(inv_resolution_, Eigen::Array3d::Zero());
  const std::ptrdiff_t base =
      i.x() + box_.size.x() * (std::ptrdiff_t{i.y()} + std::ptrdiff_t{box_.size.y()} * i.z());
  const std::ptrdiff_t* const step = step_;
  const float* const d = distance_.data() + base;
  const double v000 = d[0], v100 = d[step[0]], v010 = d[step[1]], v110 = d[step[0] + step[1]];
  const double v001 = d[step[2]], v101 = d[step[0] + step[2]], v011 = d[step[1] + step[2]];
  const double v111 = d[step[0] + step[1] + step[2]];
  const double tx = t[0], ty = t[1], tz = t[2];
  // along x on the four edges, then y, then z
  const double c00 = v000 + tx * (v100 - v000), c10 = v010 + tx * (v110 - v010);
  const double c01 = v001 + tx * (v101 - v001), c11 = v011 + tx * (v111 - v011);
  const double c0 = c00 + ty * (c10 - c00), c1 = c01 + ty * (c11 - c01);
  value = c0 + tz * (c1 - c0);
  const double dx0 = (v100 - v000) + ty * ((v110 - v010) - (v100 - v000));
  const double dx1 = (v101 - v001) + ty * ((v111 - v011) - (v101 - v001));
  gradient = Eigen::Vector3d(live[0] * (dx0 + tz * (dx1 - dx0)),
                             live[1] * ((c10 - c00) + tz * ((c11 - c01) - (c10 - c00))),
                             live[2] * (c1 - c0));
}

traj::DistanceSample Esdf::evaluate(const Eigen::Vector3d& p, double /*t*/) const {
  traj::DistanceSample s = evaluateBox(p);
  // The solid half-spaces (esdf.hpp): the plane's signed distance where it is lower.
  if (solid_below_ && p.z() - *solid_below_ < s.distance) {
    s.distance = p.z() - *solid_below_;
    s.gradient = Eigen::Vector3d::UnitZ();
  }
  if (solid_above_ && *solid_above_ - p.z() < s.distance) {
    s.distance = *solid_above_ - p.z();
    s.gradient = -Eigen::Vector3d::UnitZ();
  }
  return s;
}

traj::DistanceSample Esdf::evaluateBox(const Eigen::Vector3d& p) const {
  traj::DistanceSample s;
  if (distance_.empty()) {  // no field yet: nothing is known anywhere
    s.distance = traj::kFreeSpaceDistance;
    s.in_domain = false;
    return s;
  }
  const Eigen::Vector3d c = p.cwiseMax(lower_).cwiseMin(upper_);
  interpolate(c, s.distance, s.gradient);
  if (c == p) return s;
  // Outside: max(e, d(c) - e), e = |p - c| (esdf.hpp); d(c) does not change along p - c (the
  // interpolation is flat across the last half voxel).
  const Eigen::Vector3d out = p - c;
  const double e = out.norm();
  const Eigen::Vector3d de = out * (1.0 / e);  // d e / d p
  s.in_domain = false;
  if (e >= s.distance - e) {
    s.distance = e;
    s.gradient = de;
  } else {
    s.distance -= e;
    s.gradient -= de;
  }
  return s;
}

std::optional<Eigen::Vector3d> nearestVoxelWithClearance(const Esdf& field,
                                                         const Eigen::Vector3d& p, double clearance,
                                                         double radius) {
  if (field.empty()) return std::nullopt;
  const VoxelBox& box = field.box();
  const double res = box.resolution;
  const Eigen::Vector3i c = voxelIndex(p, res);
  const int reach = static_cast<int>(std::ceil(radius / res)) + 1;
  std::optional<Eigen::Vector3d> best;
  double best_d2 = radius * radius;
  for (int dz = -reach; dz <= reach; ++dz) {
    for (int dy = -reach; dy <= reach; ++dy) {
      for (int dx = -reach; dx <= reach; ++dx) {
        const Eigen::Vector3i v = c + Eigen::Vector3i(dx, dy, dz);
        const Eigen::Vector3d centre = voxelCenter(v, res);
        const double d2 = (centre - p).squaredNorm();
        if (d2 > best_d2 || (best && d2 == best_d2)) continue;
        if (!box.contains(v) || field.voxelDistance(v) < clearance) continue;
        best = centre;
        best_d2 = d2;
      }
    }
  }
  return best;
}

}  // namespace gpa::map
