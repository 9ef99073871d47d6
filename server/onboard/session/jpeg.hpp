// JPEG encoding of the FPV frames (OpenCV imgcodecs, libjpeg underneath), in a file of its own so
// that OpenCV's headers reach no other translation unit.
#pragma once

#include <string>

#include "hardware/link/sensors.hpp"

namespace gpa::session {

// The JPEG file of an RGB image at `quality` (1..100). Throws std::invalid_argument on an empty
// or malformed image.
std::string encodeJpeg(const link::RgbImage& image, int quality);

}  // namespace gpa::session
