#include "server/onboard/session/jpeg.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace gpa::session {

std::string encodeJpeg(const link::RgbImage& image, int quality) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() !=
          static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 3) {
    throw std::invalid_argument(
        "encodeJpeg: the image is empty or its size does not match width x height x 3");
  }
  // OpenCV wants BGR; the Mat header wraps our pixels without a copy, cvtColor makes the one copy.
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".jpg", bgr, out, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("encodeJpeg: OpenCV could not encode the frame");
  }
  return std::string(out.begin(), out.end());
}

}  // namespace gpa::session
