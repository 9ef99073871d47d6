// Pupil Capture's gaze messages, decoded (hardware/README.md, Pupil Core). A message of Pupil's
// data socket is a topic frame and a MessagePack map; two kinds carry gaze:
//
//   surfaces.<name>   the surface tracker's event, one per world-camera frame: gaze_on_surfaces[],
//                     each {norm_pos: [x, y], confidence, on_surf, timestamp}, in units of the
//                     surface's size with the origin at its bottom-left corner, undistorted;
//   gaze.<...>        a gaze datum of the world camera (a head-fixed setup): {norm_pos: [x, y],
//                     confidence, timestamp}, the world image with the origin at its bottom-left.
//
// Timestamps are Pupil time (s). The payload is read through nlohmann-json's MessagePack reader
// and the project's FieldReader, so that every error names the field's path in the vocabulary of
// every other parser here ("surfaces.fpv: gaze_on_surfaces[2].confidence: 1.5 is outside
// 0.0..1.0").
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace gpa::pupil {

struct PupilGaze {
  double x = 0.0,
         y = 0.0;  // norm_pos: 0..1 on the surface (or the world image), origin bottom-left
  double confidence = 0.0;  // 0..1
  double timestamp = 0.0;   // Pupil time, s
  bool on_surface = true;   // surfaces: on_surf (the look falls within the surface); gaze: true
};

// A message that is not the gaze the subscription asked for (std::invalid_argument): what() names
// the topic and the field ("surfaces.fpv: gaze_on_surfaces[0].norm_pos[1]: must be finite, got
// null"; "gaze.3d.01.: not MessagePack: ...").
class MessageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The gaze of one message, oldest first, as the message lists it. `subscription` is the topic
// prefix subscribed to ("surfaces.fpv" or "gaze."): a topic outside it, or a surface of another
// name, is an error. Payloads over 1 MiB and messages of more than 1000 gaze data are refused.
std::vector<PupilGaze> decodeGaze(std::string_view topic, std::span<const std::uint8_t> payload,
                                  std::string_view subscription);

// Surface coordinates (origin bottom-left) -> the FPV image normalised as the session takes it
// (0..1, origin top-left): u = x, v = 1 - y.
inline void surfaceToImage(const PupilGaze& g, double& u, double& v) {
  u = g.x;
  v = 1.0 - g.y;
}

}  // namespace gpa::pupil
