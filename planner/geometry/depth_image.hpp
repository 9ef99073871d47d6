// A metric depth image: row-major, depth along the optical axis in metres, 0 = no return.
// Decoding from files (16-bit PNG in millimetres) lives outside the planner
// (server/files/map_files).
#pragma once

#include <cstddef>
#include <vector>

namespace gpa::geometry {

struct DepthImage {
  int width = 0;
  int height = 0;
  std::vector<float> depth;  // width * height, metres; 0 (or non-finite) = no return

  DepthImage() = default;
  DepthImage(int w, int h)
      : width(w), height(h), depth(static_cast<size_t>(w) * static_cast<size_t>(h), 0.0f) {}
  float& at(int u, int v) {
    return depth[static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)];
  }
  float at(int u, int v) const {
    return depth[static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)];
  }
};

}  // namespace gpa::geometry
