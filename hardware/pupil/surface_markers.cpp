#include "hardware/pupil/surface_markers.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cstdint>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace gpa::pupil {

MarkerImage tag36h11Marker(int id, int quiet) {
  if (id < 0 || id >= kTag36h11Count)
    throw std::invalid_argument("marker id: " + std::to_string(id) + " is outside 0.." +
                                std::to_string(kTag36h11Count - 1) + " (tag36h11)");
  if (quiet < 0 || quiet > 16)
    throw std::invalid_argument("marker quiet zone: " + std::to_string(quiet) +
                                " is outside 0..16 modules");
  const std::unique_ptr<apriltag_family_t, void (*)(apriltag_family_t*)> family(tag36h11_create(),
                                                                                tag36h11_destroy);
  const apriltag_family_t& f = *family;
  // The family's layout (as AprilTag draws its tags): total_width modules a side, the black
  // border a ring of width_at_border modules inside one white module, the code's bits (the
  // most significant first) white where set, at (bit_x, bit_y) from the border's outer corner.
  const int border = (f.total_width - f.width_at_border) / 2;
  MarkerImage m;
  m.size = f.total_width + 2 * quiet;
  m.black.assign(static_cast<std::size_t>(m.size * m.size), false);
  auto set = [&](int x, int y, bool black) {
    m.black[static_cast<std::size_t>((y + quiet) * m.size + x + quiet)] = black;
  };
  for (int y = border; y < border + f.width_at_border; ++y)
    for (int x = border; x < border + f.width_at_border; ++x) set(x, y, true);
  const std::uint64_t code = f.codes[id];
  for (std::uint32_t i = 0; i < f.nbits; ++i)
    if (code & (std::uint64_t{1} << (f.nbits - i - 1)))
      set(static_cast<int>(f.bit_x[i]) + border, static_cast<int>(f.bit_y[i]) + border, false);
  return m;
}

std::string markerSvg(const MarkerImage& m) {
  std::ostringstream svg;
  svg << "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 " << m.size << ' ' << m.size
      << "\" shape-rendering=\"crispEdges\"><rect width=\"" << m.size << "\" height=\"" << m.size
      << "\" fill=\"#fff\"/><path fill=\"#000\" d=\"";
  for (int r = 0; r < m.size; ++r)
    for (int c = 0; c < m.size; ++c)
      if (m.at(r, c)) svg << 'M' << c << ' ' << r << "h1v1h-1z";
  svg << "\"/></svg>\n";
  return svg.str();
}

}  // namespace gpa::pupil
