// Real cameras' pure parts (hardware/camera): the --fpv/--depth source names, the frames' health
// (wrong size or format, blank, frozen, stalled) on synthetic frames with known answers, the pose
// at a frame's capture time against an analytic motion, and the conversions of depth counts and
// BGR. The streams themselves, from GStreamer's test sources, are tests/api/test_camera_streams.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <random>

#include "hardware/camera/captured_cameras.hpp"
#include "hardware/camera/frame_health.hpp"
#include "hardware/camera/pose_history.hpp"
#include "hardware/camera/stream_source.hpp"

namespace {

using namespace gpa::camera;

constexpr std::int64_t kMs = 1'000'000;

RawFrame noiseFrame(int w, int h, int channels, int bytes, std::uint32_t seed, std::int64_t ns) {
  RawFrame f;
  f.width = w;
  f.height = h;
  f.channels = channels;
  f.bytes_per_channel = bytes;
  f.data.resize(static_cast<std::size_t>(w * h * channels * bytes));
  std::mt19937 rng(seed);
  for (auto& b : f.data) b = static_cast<std::uint8_t>(rng());
  f.steady_ns = ns;
  return f;
}

TEST(StreamSource, NamesParse) {
  EXPECT_EQ(parseStreamSource("sim").kind, StreamSource::Kind::kSim);
  const StreamSource v = parseStreamSource("v4l2:/dev/video2");
  EXPECT_EQ(v.kind, StreamSource::Kind::kV4l2);
  EXPECT_EQ(v.device, "/dev/video2");
  EXPECT_EQ(parseStreamSource("/dev/video0").device, "/dev/video0");
  const StreamSource g = parseStreamSource("gst: videotestsrc ! videoconvert ");
  EXPECT_EQ(g.kind, StreamSource::Kind::kGStreamer);
  EXPECT_EQ(g.pipeline, "videotestsrc ! videoconvert ! appsink drop=true max-buffers=1 sync=false");
  EXPECT_EQ(parseStreamSource("gst:videotestsrc ! appsink name=s").pipeline,
            "videotestsrc ! appsink name=s");  // its own appsink is kept
  EXPECT_EQ(g.describe(), "gst:" + g.pipeline);
}

TEST(StreamSource, BadNamesAreNamed) {
  auto error = [](std::string_view s) -> std::string {
    try {
      parseStreamSource(s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("usb"), "\"usb\": expected sim, v4l2:/dev/videoN or gst:PIPELINE");
  EXPECT_EQ(error("gst:   "), "gst: the pipeline is empty");
  EXPECT_EQ(error("v4l2:video0"), "v4l2: \"video0\" is not a device path (/dev/videoN)");
  EXPECT_EQ(error("v4l2:/dev/"), "v4l2: \"/dev/\" is not a device path (/dev/videoN)");
  EXPECT_EQ(error(std::string("sim\0x", 5)), "contains a NUL character");
  EXPECT_NE(error(std::string(5000, 'a')).find("over the limit"), std::string::npos);
  EXPECT_EQ(error(""), "\"\": expected sim, v4l2:/dev/videoN or gst:PIPELINE");
}

TEST(FrameHealth, NoisyFramesOfTheRightSizePass) {
  FrameHealth h({.width = 8, .height = 6, .depth = false});
  EXPECT_EQ(h.state(0), StreamState::kWaiting);
  EXPECT_EQ(h.reason(0), "no frame yet");
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(h.check(noiseFrame(8, 6, 3, 1, i, i * 33 * kMs)));
  EXPECT_EQ(h.state(4 * 33 * kMs), StreamState::kOk);
  EXPECT_EQ(h.reason(4 * 33 * kMs), "");
  EXPECT_TRUE(h.check(noiseFrame(8, 6, 1, 1, 9, 200 * kMs)));  // grey is an FPV image too
}

TEST(FrameHealth, WrongSizeAndFormatAreRefused) {
  FrameHealth fpv({.width = 8, .height = 6, .depth = false});
  EXPECT_FALSE(fpv.check(noiseFrame(16, 6, 3, 1, 1, 0)));
  EXPECT_EQ(fpv.state(0), StreamState::kWrongSize);
  EXPECT_EQ(fpv.reason(0), "16 x 6, the rig says 8 x 6");
  EXPECT_FALSE(fpv.check(noiseFrame(8, 6, 1, 2, 1, 0)));
  EXPECT_EQ(fpv.state(0), StreamState::kWrongFormat);
  EXPECT_NE(fpv.reason(0).find("16-bit 1-channel frames; an FPV stream must be 8-bit"),
            std::string::npos);
  FrameHealth depth({.width = 8, .height = 6, .depth = true});
  EXPECT_FALSE(depth.check(noiseFrame(8, 6, 3, 1, 1, 0)));
  EXPECT_NE(depth.reason(0).find("a depth stream must be 16-bit single-channel"),
            std::string::npos);
  EXPECT_TRUE(depth.check(noiseFrame(8, 6, 1, 2, 2, kMs)));
  RawFrame short_data = noiseFrame(8, 6, 1, 2, 3, 2 * kMs);
  short_data.data.pop_back();
  EXPECT_FALSE(depth.check(short_data));
  EXPECT_EQ(depth.state(2 * kMs), StreamState::kWrongSize);
}

TEST(FrameHealth, BlankImagesAreRefused) {
  FrameHealth fpv({.width = 4, .height = 4, .depth = false});
  RawFrame f = noiseFrame(4, 4, 3, 1, 1, 0);
  for (std::size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<std::uint8_t>(16 + i % 3);
  EXPECT_FALSE(fpv.check(f));  // 16..18: within 2 counts
  EXPECT_EQ(fpv.state(0), StreamState::kBlank);
  EXPECT_EQ(fpv.reason(0), "every pixel within 2 counts of 16 (a covered lens, a dark sensor?)");
  f.data[5] = 19;  // 16..19: not blank
  f.steady_ns = kMs;
  EXPECT_TRUE(fpv.check(f));
  FrameHealth depth({.width = 4, .height = 4, .depth = true});
  RawFrame d = noiseFrame(4, 4, 1, 2, 1, 0);
  std::fill(d.data.begin(), d.data.end(), 0);
  EXPECT_FALSE(depth.check(d));
  EXPECT_EQ(depth.reason(0), "no depth return in any pixel");
  const std::uint16_t two_metres = 2000;
  for (std::size_t i = 0; i < d.data.size(); i += 2) std::memcpy(&d.data[i], &two_metres, 2);
  d.steady_ns = kMs;
  EXPECT_FALSE(depth.check(d));
  EXPECT_EQ(depth.reason(kMs), "every pixel at the same depth (2000 counts)");
}

TEST(FrameHealth, RepeatsAreWithheldAndFreezeAfterFrozenS) {
  FrameHealth h({.width = 8, .height = 6, .depth = false, .stall_s = 0.5, .frozen_s = 1.0});
  RawFrame f = noiseFrame(8, 6, 3, 1, 7, 0);
  EXPECT_TRUE(h.check(f));
  for (int i = 1; i <= 29; ++i) {  // the same buffer again at 30 Hz for 0.97 s
    f.steady_ns = i * 33 * kMs + i * kMs / 3;
    EXPECT_FALSE(h.check(f)) << i;  // a repeat is no new frame
    EXPECT_EQ(h.state(f.steady_ns), StreamState::kOk) << i;
  }
  f.steady_ns = 1000 * kMs;
  EXPECT_FALSE(h.check(f));
  EXPECT_EQ(h.state(f.steady_ns), StreamState::kFrozen);
  EXPECT_EQ(h.reason(f.steady_ns), "the same image for 1.0 s");
  EXPECT_TRUE(h.check(noiseFrame(8, 6, 3, 1, 8, 1033 * kMs)));  // moving again
  EXPECT_EQ(h.state(1033 * kMs), StreamState::kOk);
}

TEST(FrameHealth, AStreamWithoutFramesStallsAndAFailureIsKept) {
  FrameHealth h({.width = 8, .height = 6, .depth = false, .stall_s = 0.5});
  EXPECT_TRUE(h.check(noiseFrame(8, 6, 3, 1, 1, 0)));
  EXPECT_EQ(h.state(499 * kMs), StreamState::kOk);
  EXPECT_EQ(h.state(1200 * kMs), StreamState::kStalled);
  EXPECT_EQ(h.reason(1200 * kMs), "no frame for 1.2 s");
  h.failed("cannot open gst:foo");
  EXPECT_EQ(h.state(1300 * kMs), StreamState::kFailed);
  EXPECT_EQ(h.reason(1300 * kMs), "cannot open gst:foo");
  EXPECT_TRUE(h.check(noiseFrame(8, 6, 3, 1, 2, 1400 * kMs)));  // reopened
  EXPECT_EQ(h.state(1400 * kMs), StreamState::kOk);
}

// A drone flying a circle while yawing: the pose between two recorded ones is the analytic pose to
// the interpolation's error (a chord of the circle, a slerp of a constant-rate yaw: exact).
TEST(PoseHistory, ThePoseAtACaptureTimeIsInterpolated) {
  auto truth = [](double t) {
    gpa::geometry::Pose p;
    p.position = Eigen::Vector3d(std::cos(t), std::sin(t), 1.0 + 0.1 * t);
    p.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.8 * t, Eigen::Vector3d::UnitZ()));
    return p;
  };
  PoseHistory h(2.0);
  EXPECT_FALSE(h.at(0.0).has_value());
  for (int k = 0; k <= 300; ++k) h.add(0.01 * k, truth(0.01 * k));
  for (double t : {1.0 + 0.003, 2.5 - 0.0071, 2.9955}) {
    const gpa::geometry::Pose p = *h.at(t), q = truth(t);
    EXPECT_LT((p.position - q.position).norm(), 0.01 * 0.01 / 8.0 + 1e-9) << t;  // chord sag
    EXPECT_LT(p.orientation.angularDistance(q.orientation), 1e-9) << t;
  }
  EXPECT_LT((h.at(-5.0)->position - truth(1.0 - 0.01).position).norm(), 0.02);  // the oldest kept
  EXPECT_LT((h.at(9.0)->position - truth(3.0).position).norm(), 1e-12);         // the newest
}

TEST(CapturedCameras, DepthCountsBecomeMetresAndBgrBecomesRgb) {
  RawFrame d;
  d.width = 3;
  d.height = 1;
  d.channels = 1;
  d.bytes_per_channel = 2;
  const std::uint16_t counts[3] = {0, 1234, 65535};
  d.data.resize(6);
  std::memcpy(d.data.data(), counts, 6);
  const gpa::geometry::DepthImage m = depthFromCounts(d, 0.001);
  EXPECT_FLOAT_EQ(m.depth[0], 0.0f);  // no return stays no return
  EXPECT_FLOAT_EQ(m.depth[1], 1.234f);
  EXPECT_FLOAT_EQ(m.depth[2], 65.535f);
  RawFrame c;
  c.width = 2;
  c.height = 1;
  c.channels = 3;
  c.bytes_per_channel = 1;
  c.data = {10, 20, 30, 40, 50, 60};  // BGR
  EXPECT_EQ(rgbFromFrame(c).rgb, (std::vector<std::uint8_t>{30, 20, 10, 60, 50, 40}));
  c.channels = 1;
  c.data = {7, 9};
  EXPECT_EQ(rgbFromFrame(c).rgb, (std::vector<std::uint8_t>{7, 7, 7, 9, 9, 9}));
}

}  // namespace
