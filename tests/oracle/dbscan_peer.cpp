// DBSCAN's points and clusters for the scikit-learn oracle (tests/oracle/dbscan/sklearn.py): noisy
// depth frames of the shipped scenarios (the D435-like camera and noise the simulated drone flies,
// at seeded poses about each start that see obstacles), sampled as Algorithm 1 samples them (every
// stride-th pixel in the perception range, the ground removed), clustered by planner/intent/dbscan
// with the generator's eps and min_points. One JSON line per frame:
//   {"frame", "eps", "min_points", "points": [[x, y, z]...], "core": [0|1...],
//    "label": [cluster or -1...], "border": [[cluster, point]...]}
// Usage: dbscan_peer [frames per scenario]
#include <cstdio>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "hardware/sim/renderer.hpp"
#include "hardware/sim/scenario.hpp"
#include "planner/intent/dbscan.hpp"
#include "planner/intent/topological_path.hpp"
#include "server/onboard/record/sim_drone.hpp"

int main(int argc, char** argv) {
  using namespace gpa;
  const int frames = argc > 1 ? std::stoi(argv[1]) : 2;
  const intent::TopologicalPathConfig config;
  const geometry::CameraModel camera = eval::defaultDepthCamera();
  const sim::DepthNoise noise = eval::defaultDepthNoise();
  const auto& k = camera.intrinsics;
  intent::Dbscan dbscan;
  for (const char* name : {"forest", "racing", "maze", "indoor"}) {
    const sim::Scenario scenario = sim::loadScenario(name);
    std::mt19937 rng(static_cast<std::uint32_t>(name[0]) * 7919u);
    std::uniform_real_distribution<double> shift(-8.0, 8.0), yaw(-3.14159, 3.14159);
    // Seeded poses about the start, in free space, whose frame holds at least 1000 points (a
    // view of obstacles, not of the sky).
    for (int f = 0, tries = 0; f < frames && tries < 500; ++tries) {
      geometry::Pose pose;
      pose.position = scenario.start.position + Eigen::Vector3d(shift(rng), shift(rng), 0.0);
      pose.orientation = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ());
      if (scenario.world.signedDistance(pose.position).distance < 0.3) continue;
      const std::uint64_t seed = rng();
      const geometry::DepthImage depth =
          sim::renderDepth(scenario.world, camera, pose, noise, seed);
      const Eigen::Isometry3d world_from_camera = pose.worldFromBody() * camera.body_from_camera;
      std::vector<float> x, y, z;
      for (int v = 0; v < depth.height; v += config.pixel_stride) {
        for (int u = 0; u < depth.width; u += config.pixel_stride) {
          const float d = depth.at(u, v);
          if (!(d >= config.min_depth && d <= config.max_depth)) continue;
          const Eigen::Vector3d p((u - k.cx) / k.fx * d, (v - k.cy) / k.fy * d, d);
          if (config.ground_height && (world_from_camera * p).z() < *config.ground_height) continue;
          x.push_back(static_cast<float>(p.x()));
          y.push_back(static_cast<float>(p.y()));
          z.push_back(static_cast<float>(p.z()));
        }
      }
      if (x.size() < 1000) continue;
      const int n = static_cast<int>(x.size());
      // Algorithm 1's settings, and two where many points lie near the core threshold.
      for (const auto& [eps, min_points] :
           {std::pair{config.eps, config.min_points}, std::pair{0.06, 8}, std::pair{0.1, 30}}) {
        dbscan.run(x.data(), y.data(), z.data(), n, eps, min_points);
        nlohmann::json out = {{"frame", std::string(name) + " " + std::to_string(f)},
                              {"eps", eps},
                              {"min_points", min_points}};
        nlohmann::json& points = out["points"] = nlohmann::json::array();
        nlohmann::json& core = out["core"] = nlohmann::json::array();
        nlohmann::json& label = out["label"] = nlohmann::json::array();
        for (int i = 0; i < n; ++i) {
          const auto s = static_cast<std::size_t>(i);
          points.push_back({x[s], y[s], z[s]});
          core.push_back(dbscan.core(i) ? 1 : 0);
          label.push_back(dbscan.label(i));
        }
        nlohmann::json& border = out["border"] = nlohmann::json::array();
        for (int c = 0; c < dbscan.clusterCount(); ++c)
          for (const int p : dbscan.borderPoints(c)) border.push_back({c, p});
        std::printf("%s\n", out.dump().c_str());
      }
      ++f;
    }
  }
  return 0;
}
