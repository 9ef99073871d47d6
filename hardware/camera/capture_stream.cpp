#include "hardware/camera/capture_stream.hpp"

#include <gst/gst.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>
#include <thread>

namespace gpa::camera {

std::int64_t steadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string checkGStreamerPipeline(const std::string& pipeline) {
  GError* error = nullptr;
  if (!gst_init_check(nullptr, nullptr, &error)) {
    std::string why = std::string("GStreamer does not start: ") + (error ? error->message : "?");
    if (error) g_error_free(error);
    return why;
  }
  GstElement* element =
      gst_parse_launch_full(pipeline.c_str(), nullptr, GST_PARSE_FLAG_FATAL_ERRORS, &error);
  std::string why;
  if (error) {
    why = std::string("the pipeline does not parse: ") + error->message;
    g_error_free(error);
  } else if (!element) {
    why = "the pipeline does not parse";
  }
  if (element) gst_object_unref(element);
  return why;
}

struct CaptureStream::Shared {
  std::string role;
  StreamSource source;
  mutable std::mutex mutex;
  std::condition_variable wake;
  bool stop = false;
  bool done = false;  // run() returned
  FrameHealth health;
  std::optional<RawFrame> newest;      // passed, not yet taken
  std::deque<std::int64_t> passed_ns;  // capture times of the last second's frames that passed
  std::optional<std::int64_t> newest_passed_ns;
  long frames = 0, refused = 0, opens = 0;
  int width = 0, height = 0;

  Shared(std::string r, StreamSource s, const FrameHealthConfig& h)
      : role(std::move(r)), source(std::move(s)), health(h) {}

  bool stopping() {
    std::lock_guard lock(mutex);
    return stop;
  }
  void fail(const std::string& why) {
    std::lock_guard lock(mutex);
    health.failed(why);
  }
  // Sleeps up to `s` unless stopped; false when stopped.
  bool pause(double s) {
    std::unique_lock lock(mutex);
    return !wake.wait_for(lock, std::chrono::duration<double>(s), [&] { return stop; });
  }
  bool open(cv::VideoCapture& capture);
  void run();
};

bool CaptureStream::Shared::open(cv::VideoCapture& capture) {
  try {
    if (source.kind == StreamSource::Kind::kGStreamer) {
      // OpenCV waits for ever on a pipeline that names an element GStreamer does not have.
      if (const std::string why = checkGStreamerPipeline(source.pipeline); !why.empty()) {
        fail("cannot open " + source.describe() + ": " + why);
        return false;
      }
      capture.open(source.pipeline, cv::CAP_GSTREAMER);
    } else {
      const FrameHealthConfig& h = health.config();
      std::vector<int> params{cv::CAP_PROP_FRAME_WIDTH, h.width, cv::CAP_PROP_FRAME_HEIGHT,
                              h.height};
      if (h.depth) {  // the 16-bit depth of a UVC depth camera (a RealSense D4xx: Z16)
        params.insert(params.end(),
                      {cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc('Z', '1', '6', ' '),
                       cv::CAP_PROP_CONVERT_RGB, 0});
      }
      capture.open(source.device, cv::CAP_V4L2, params);
    }
  } catch (const cv::Exception& e) {
    fail(std::string("cannot open ") + source.describe() + ": " + e.what());
    return false;
  }
  if (!capture.isOpened()) {
    fail("cannot open " + source.describe() +
         (source.kind == StreamSource::Kind::kGStreamer
              ? " (is the pipeline valid, its elements installed, its device present?)"
              : " (no such device, busy, or no permission?)"));
    return false;
  }
  std::lock_guard lock(mutex);
  ++opens;
  return true;
}

void CaptureStream::Shared::run() {
  cv::Mat image;
  while (!stopping()) {
    cv::VideoCapture capture;
    if (!open(capture)) {
      if (!pause(1.0)) return;
      continue;
    }
    for (;;) {
      bool got = false;
      try {
        got = capture.grab();
      } catch (const cv::Exception&) {
        got = false;
      }
      std::int64_t stamp = steadyNowNs();
      if (stopping()) return;
      if (!got) {
        fail("the stream ended (" + source.describe() +
             "): the device vanished or the pipeline stopped");
        break;
      }
      if (source.kind == StreamSource::Kind::kV4l2) {
        const double ms = capture.get(cv::CAP_PROP_POS_MSEC);  // the driver's buffer timestamp
        const auto driver = static_cast<std::int64_t>(ms * 1e6);
        if (ms > 0.0 && driver <= stamp && stamp - driver < 1'000'000'000) stamp = driver;
      }
      try {
        if (!capture.retrieve(image)) continue;
      } catch (const cv::Exception&) {
        continue;
      }
      RawFrame f;
      f.width = image.cols;
      f.height = image.rows;
      f.channels = image.channels();
      f.bytes_per_channel = static_cast<int>(image.elemSize1());
      f.steady_ns = stamp;
      const cv::Mat packed = image.isContinuous() ? image : image.clone();
      const auto* p = packed.ptr<std::uint8_t>();
      f.data.assign(p, p + packed.total() * packed.elemSize());
      std::lock_guard lock(mutex);
      f.number = ++frames;
      width = f.width;
      height = f.height;
      if (!health.check(f)) {
        ++refused;
        continue;
      }
      passed_ns.push_back(stamp);
      while (!passed_ns.empty() && stamp - passed_ns.front() > 1'000'000'000) passed_ns.pop_front();
      newest_passed_ns = stamp;
      newest = std::move(f);
    }
    if (!pause(1.0)) return;
  }
}

CaptureStream::CaptureStream(std::string role, const StreamSource& source,
                             const FrameHealthConfig& health)
    : shared_(std::make_shared<Shared>(std::move(role), source, health)) {
  std::thread([shared = shared_] {
    shared->run();
    std::lock_guard lock(shared->mutex);
    shared->done = true;
    shared->wake.notify_all();
  }).detach();
}

CaptureStream::~CaptureStream() {
  std::unique_lock lock(shared_->mutex);
  shared_->stop = true;
  shared_->wake.notify_all();
  // A read that waits for a frame that never comes cannot be interrupted: after 1 s the thread,
  // which holds its own reference to the shared state, is left to end with its read or the process.
  shared_->wake.wait_for(lock, std::chrono::seconds(1), [&] { return shared_->done; });
}

std::optional<RawFrame> CaptureStream::take() {
  std::lock_guard lock(shared_->mutex);
  return std::exchange(shared_->newest, std::nullopt);
}

StreamStatus CaptureStream::status() const {
  const std::int64_t now = steadyNowNs();
  std::lock_guard lock(shared_->mutex);
  StreamStatus s;
  s.role = shared_->role;
  s.source = shared_->source.describe();
  s.state = shared_->health.state(now);
  s.reason = shared_->health.reason(now);
  s.frames = shared_->frames;
  s.refused = shared_->refused;
  s.opens = shared_->opens;
  std::size_t recent = 0;
  for (const std::int64_t t : shared_->passed_ns) recent += (now - t <= 1'000'000'000) ? 1 : 0;
  s.rate_hz = static_cast<double>(recent);
  if (shared_->newest_passed_ns)
    s.age_ms = static_cast<double>(now - *shared_->newest_passed_ns) * 1e-6;
  s.width = shared_->width;
  s.height = shared_->height;
  return s;
}

const std::string& CaptureStream::role() const { return shared_->role; }

}  // namespace gpa::camera
