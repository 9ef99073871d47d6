#include "server/onboard/session/millimetre_depth.hpp"

#include <cmath>

namespace gpa::session {

std::optional<link::DepthFrame> MillimetreDepthCamera::poll(double now) {
  std::optional<link::DepthFrame> f = camera_->poll(now);
  if (f) {
    for (float& z : f->image.depth) {
      const double mm =
          std::isfinite(z) && z > 0.0f ? std::round(static_cast<double>(z) * 1000.0) : 0.0;
      z = mm > 65535.0 ? 0.0f : static_cast<float>(mm) * 0.001f;  // as readDepthPng reads it back
    }
  }
  return f;
}

}  // namespace gpa::session
