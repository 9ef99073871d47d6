// The markers that make the console's FPV panel a surface for Pupil Capture's surface tracker:
// AprilTags of the tag36h11 family (the tracker's default), drawn from the family's own codes and
// bit layout (Debian's libapriltag-dev, tag36h11_create), each with the white border the tracker
// needs. Their layout on the panel: web/README.md, Eye tracker markers.
#pragma once

#include <string>
#include <vector>

namespace gpa::pupil {

inline constexpr int kTag36h11Count = 587;  // codes of the family

// A marker as square modules, row-major from the top-left, true = black.
struct MarkerImage {
  int size = 0;  // modules a side
  std::vector<bool> black;
  bool at(int row, int col) const { return black[static_cast<std::size_t>(row * size + col)]; }
};

// The tag36h11 tag `id` (0..586): the family's 10 x 10 modules (the black border ring inside a
// one-module white ring), with `quiet` more white modules on every side. Throws
// std::invalid_argument for an id outside the family or a negative quiet zone.
MarkerImage tag36h11Marker(int id, int quiet = 1);

// An SVG of the marker: one unit a module (viewBox 0 0 size size), crisp edges, a white ground
// and one path of the black modules.
std::string markerSvg(const MarkerImage& marker);

}  // namespace gpa::pupil
