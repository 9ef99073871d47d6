// DBSCAN with the eps-ball in 3-D (planner/intent/dbscan) against textbook DBSCAN (Ester et al.
// 1996: regionQuery by brute force over every point, expandCluster with a growing seed list),
// written from the paper in double precision: the same core points, the same clusters of them,
// each border point listed by the cluster the textbook gives it to and only by clusters with a
// core point within eps, the same noise. On points of noisy depth images (nested frames before a
// wall, each hiding pieces of the ones behind) and on random clouds of blobs, sheets and noise;
// a cross-check against scikit-learn's DBSCAN is the oracle test tests/oracle/dbscan.
#include <gtest/gtest.h>

#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>

#include "common/depth_raycast.hpp"
#include "common/intent_scenes.hpp"
#include "planner/intent/dbscan.hpp"

namespace gpa::intent {
namespace {

struct Cloud {
  std::vector<float> x, y, z;
  void add(const Eigen::Vector3d& p) {
    x.push_back(static_cast<float>(p.x()));
    y.push_back(static_cast<float>(p.y()));
    z.push_back(static_cast<float>(p.z()));
  }
  int size() const { return static_cast<int>(x.size()); }
  Eigen::Vector3d at(int i) const {
    const auto k = static_cast<std::size_t>(i);
    return {x[k], y[k], z[k]};
  }
};

// Textbook labels: cluster ids from 1 in the order found, -1 noise; `core` per point.
struct Textbook {
  std::vector<int> label;
  std::vector<bool> core;
};
Textbook textbookDbscan(const Cloud& c, double eps, int min_points) {
  const int n = c.size();
  auto regionQuery = [&](int i) {
    std::vector<int> out;
    for (int q = 0; q < n; ++q)
      if ((c.at(q) - c.at(i)).norm() <= eps) out.push_back(q);
    return out;
  };
  constexpr int kUnclassified = 0, kNoise = -1;
  Textbook t;
  t.label.assign(static_cast<std::size_t>(n), kUnclassified);
  t.core.assign(static_cast<std::size_t>(n), false);
  int next = 1;
  for (int p = 0; p < n; ++p) {
    if (t.label[static_cast<std::size_t>(p)] != kUnclassified) continue;
    const std::vector<int> seeds = regionQuery(p);
    if (static_cast<int>(seeds.size()) < min_points) {
      t.label[static_cast<std::size_t>(p)] = kNoise;
      continue;
    }
    const int id = next++;
    for (const int q : seeds) t.label[static_cast<std::size_t>(q)] = id;
    std::deque<int> queue(seeds.begin(), seeds.end());
    while (!queue.empty()) {
      const int q = queue.front();
      queue.pop_front();
      const std::vector<int> result = regionQuery(q);
      if (static_cast<int>(result.size()) < min_points) continue;
      t.core[static_cast<std::size_t>(q)] = true;
      for (const int r : result) {
        int& k = t.label[static_cast<std::size_t>(r)];
        if (k == kUnclassified || k == kNoise) {
          if (k == kUnclassified) queue.push_back(r);
          k = id;
        }
      }
    }
  }
  return t;
}

// Every claim of the header, point by point, against the textbook.
void expectSameAsTextbook(const Cloud& c, double eps, int min_points) {
  Dbscan d;
  d.run(c.x.data(), c.y.data(), c.z.data(), c.size(), eps, min_points);
  const Textbook t = textbookDbscan(c, eps, min_points);
  std::map<int, int> ours_of_theirs, theirs_of_ours;
  std::vector<std::set<int>> listed(static_cast<std::size_t>(c.size()));
  for (int k = 0; k < d.clusterCount(); ++k) {
    for (const int p : d.borderPoints(k)) listed[static_cast<std::size_t>(p)].insert(k);
  }
  int core = 0, border = 0, noise = 0;
  for (int i = 0; i < c.size(); ++i) {
    const auto s = static_cast<std::size_t>(i);
    ASSERT_EQ(d.core(i), t.core[s]) << "point " << i;
    if (t.core[s]) {  // (the core points first: they name the clusters)
      ++core;
      // one cluster of ours for each of the textbook's, and back
      const auto [a, new_a] = ours_of_theirs.emplace(t.label[s], d.label(i));
      ASSERT_EQ(a->second, d.label(i)) << "point " << i << " is in another cluster";
      const auto [b, new_b] = theirs_of_ours.emplace(d.label(i), t.label[s]);
      ASSERT_EQ(b->second, t.label[s]) << "point " << i << " joins two clusters";
      EXPECT_TRUE(listed[s].empty());
    }
  }
  for (int i = 0; i < c.size(); ++i) {
    const auto s = static_cast<std::size_t>(i);
    if (t.core[s]) continue;
    if (t.label[s] > 0) {
      ++border;
      ASSERT_FALSE(listed[s].empty()) << "border point " << i << " left as noise";
      EXPECT_EQ(listed[s].count(ours_of_theirs.at(t.label[s])), 1u)
          << "border point " << i << " not listed by the textbook's cluster";
      for (const int k : listed[s]) {  // each listing cluster has a core point within eps
        bool near = false;
        for (const int q : d.corePoints(k)) near = near || (c.at(q) - c.at(i)).norm() <= eps;
        EXPECT_TRUE(near) << "border point " << i << " listed by cluster " << k;
      }
    } else {
      ++noise;
      EXPECT_EQ(d.label(i), -1);
      EXPECT_TRUE(listed[s].empty()) << "noise point " << i << " listed";
    }
  }
  EXPECT_EQ(d.clusterCount(), static_cast<int>(ours_of_theirs.size()));
  int members = 0;
  for (int k = 0; k < d.clusterCount(); ++k) members += static_cast<int>(d.corePoints(k).size());
  EXPECT_EQ(members, core);
  std::printf("%d points: %d clusters, %d core, %d border, %d noise\n", c.size(), d.clusterCount(),
              core, border, noise);
}

TEST(Dbscan, AgreesWithTextbookDbscanOnNoisyDepthImages) {
  // Three nested free-floating frames and a wall (every 8th pixel: the truth is quadratic).
  traj::AnalyticDistanceField w = test::emptyScene();
  for (const auto& [x, h] : {std::pair{1.5, 0.3}, std::pair{2.5, 0.8}, std::pair{3.5, 1.4}}) {
    const double b = 0.1, z = 1.0;
    w.boxes.push_back(
        {Eigen::Vector3d(x, -h - b, z + h), Eigen::Vector3d(x + 0.1, h + b, z + h + b)});
    w.boxes.push_back(
        {Eigen::Vector3d(x, -h - b, z - h - b), Eigen::Vector3d(x + 0.1, h + b, z - h)});
    w.boxes.push_back({Eigen::Vector3d(x, h, z - h), Eigen::Vector3d(x + 0.1, h + b, z + h)});
    w.boxes.push_back({Eigen::Vector3d(x, -h - b, z - h), Eigen::Vector3d(x + 0.1, -h, z + h)});
  }
  w.boxes.push_back({Eigen::Vector3d(4.3, -10, 0), Eigen::Vector3d(4.5, 10, 4)});
  const geometry::CameraModel cam;
  const geometry::Pose pose = test::poseAt(test::kDronePosition);
  for (unsigned seed = 1; seed <= 3; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    geometry::DepthImage depth = test::renderDepth(w, cam, pose);
    test::corruptDepth(depth, seed, 0.05, 0.003, 0.02);
    Cloud c;
    for (int v = 0; v < depth.height; v += 8)
      for (int u = 0; u < depth.width; u += 8) {
        const double z = depth.at(u, v);
        if (z >= 0.2 && z <= 4.5) c.add(cam.backProject(u, v, z));
      }
    expectSameAsTextbook(c, 0.2, 5);
  }
}

TEST(Dbscan, AgreesWithTextbookDbscanOnRandomClouds) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    std::mt19937 rng(seed);
    std::normal_distribution<double> normal;
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Cloud c;
    for (int b = 0; b < 6; ++b) {  // blobs of growing spread: dense cores, sparse fringes
      const Eigen::Vector3d centre(4 * unit(rng), 4 * unit(rng), 2 * unit(rng));
      const double spread = 0.05 + 0.1 * b;
      for (int i = 0; i < 250; ++i)
        c.add(centre + spread * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)));
    }
    for (int i = 0; i < 600; ++i)  // a sheet, sampled about as densely as eps
      c.add(Eigen::Vector3d(5 + 2 * unit(rng), 3 * unit(rng), 0.01 * normal(rng)));
    for (int i = 0; i < 300; ++i)  // noise over the whole box
      c.add(Eigen::Vector3d(7 * unit(rng), 4 * unit(rng), 2 * unit(rng)));
    for (const auto& [eps, min_points] :
         {std::pair{0.2, 5}, std::pair{0.12, 3}, std::pair{0.3, 12}}) {
      SCOPED_TRACE("eps " + std::to_string(eps) + ", min_points " + std::to_string(min_points));
      expectSameAsTextbook(c, eps, min_points);
    }
  }
}

TEST(Dbscan, EdgeCasesAndBadInput) {
  Dbscan d;
  d.run(nullptr, nullptr, nullptr, 0, 0.2, 5);  // no points: no clusters
  EXPECT_EQ(d.clusterCount(), 0);
  const float x[] = {0.0f, 0.1f, 5.0f}, y[] = {0.0f, 0.0f, 0.0f}, z[] = {0.0f, 0.0f, 0.0f};
  d.run(x, y, z, 3, 0.2, 1);  // min_points 1: every point is core
  EXPECT_EQ(d.clusterCount(), 2);
  EXPECT_EQ(d.label(0), d.label(1));
  EXPECT_NE(d.label(0), d.label(2));
  d.run(x, y, z, 3, 0.2, 3);  // none has 3 within eps: all noise
  EXPECT_EQ(d.clusterCount(), 0);
  EXPECT_EQ(d.label(0), -1);
  EXPECT_THROW(d.run(x, y, z, 3, 0.0, 5), std::invalid_argument);
  EXPECT_THROW(d.run(x, y, z, 3, 0.2, 0), std::invalid_argument);
  const float far[] = {0.0f, 1e6f};
  EXPECT_THROW(d.run(far, y, z, 2, 0.001, 5), std::invalid_argument);  // too many cells
  const float bad[] = {0.0f, std::numeric_limits<float>::quiet_NaN()};
  EXPECT_THROW(d.run(bad, y, z, 2, 0.2, 5), std::invalid_argument);
}

}  // namespace
}  // namespace gpa::intent
