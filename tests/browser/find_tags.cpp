// gpa-find-tags IMAGE: the tag36h11 AprilTags in an image, found by AprilTag's own detector
// (Debian's libapriltag, the detector Pupil Capture's surface tracker builds on), one JSON line
// each: {"id", "hamming", "corners": [[x, y] x 4]} in the image's pixels. The browser tests read
// a screenshot of the console's FPV panel with it. Exit status 2 when the image cannot be read.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: gpa-find-tags IMAGE\n");
    return 2;
  }
  cv::Mat grey = cv::imread(argv[1], cv::IMREAD_GRAYSCALE);
  if (grey.empty()) {
    std::fprintf(stderr, "gpa-find-tags: %s: not an image OpenCV can read\n", argv[1]);
    return 2;
  }
  image_u8_t image{grey.cols, grey.rows, static_cast<int32_t>(grey.step), grey.data};
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->quad_decimate = 1.0f;
  detector->nthreads = 1;
  zarray_t* found = apriltag_detector_detect(detector, &image);
  for (int i = 0; i < zarray_size(found); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(found, i, &d);
    std::printf(
        "{\"id\":%d,\"hamming\":%d,\"corners\":[[%.2f,%.2f],[%.2f,%.2f],[%.2f,%.2f],[%.2f,%.2f]]}"
        "\n",
        d->id, d->hamming, d->p[0][0], d->p[0][1], d->p[1][0], d->p[1][1], d->p[2][0], d->p[2][1],
        d->p[3][0], d->p[3][1]);
  }
  apriltag_detections_destroy(found);
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
  return 0;
}
