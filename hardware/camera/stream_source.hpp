// Where a camera's frames come from, as gpa-server's --fpv and --depth name it:
//   sim                 the simulator renders them (the default)
//   v4l2:/dev/videoN    a V4L2 device through OpenCV's V4L2 backend ("/dev/videoN" alone too)
//   gst:PIPELINE        a GStreamer pipeline through OpenCV's GStreamer backend, for example
//                       "gst:v4l2src device=/dev/video2 ! video/x-raw,format=GRAY16_LE ! appsink";
//                       without an appsink of its own, "! appsink drop=true max-buffers=1
//                       sync=false" is appended (the newest frame wins, none queue up).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace gpa::camera {

struct StreamSource {
  enum class Kind { kSim, kV4l2, kGStreamer };
  Kind kind = Kind::kSim;
  std::string device;            // kV4l2: the device's path
  std::string pipeline;          // kGStreamer: the pipeline as OpenCV opens it (with its appsink)
  std::string describe() const;  // "sim", "v4l2:/dev/video0", "gst:<pipeline>"
};

// Throws std::invalid_argument naming what is wrong ("\"usb\": expected sim, v4l2:/dev/videoN or
// gst:PIPELINE"; "gst: the pipeline is empty").
StreamSource parseStreamSource(std::string_view spec);

}  // namespace gpa::camera
