// Real camera streams from GStreamer's test sources (videotestsrc, Debian's
// gstreamer1.0-plugins-base) through OpenCV's GStreamer backend, as gpa-server's --fpv and --depth
// open them: an FPV stream and a 16-bit depth stream reach the link's camera interfaces, each frame
// stamped with its capture time and given the vehicle's pose then; a frozen, a blank, a wrongly
// sized and a missing source are each detected and named; a source that ends is reopened. Real
// time (label `live`): frame rates and ages are measured, with bounds a busy machine meets.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "hardware/camera/capture_stream.hpp"
#include "hardware/camera/captured_cameras.hpp"

namespace {

using namespace gpa::camera;
using Clock = std::chrono::steady_clock;

// A vehicle moving along x at 1 m/s on the test's clock (seconds since its start).
class MovingVehicle final : public gpa::link::Vehicle {
 public:
  gpa::link::VehicleState state() const override {
    gpa::link::VehicleState s;
    s.t = now();
    s.position = Eigen::Vector3d(s.t, 0.0, 1.0);
    return s;
  }
  void command(const gpa::link::TrajectorySetpoint&) override {}
  double now() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  Clock::time_point start_ = Clock::now();
};

FrameHealthConfig healthOf(int w, int h, bool depth) {
  FrameHealthConfig c;
  c.width = w;
  c.height = h;
  c.depth = depth;
  c.stall_s = 0.5;
  c.frozen_s = 1.0;
  return c;
}

// Waits up to `limit_s` for the stream's state to become `want`.
StreamStatus waitFor(const CaptureStream& s, StreamState want, double limit_s) {
  const auto until = Clock::now() + std::chrono::duration<double>(limit_s);
  StreamStatus st = s.status();
  while (st.state != want && Clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    st = s.status();
  }
  return st;
}

gpa::geometry::CameraModel modelOf(int w, int h) {
  gpa::geometry::CameraModel m;
  m.intrinsics.width = w;
  m.intrinsics.height = h;
  m.intrinsics.cx = (w - 1) / 2.0;
  m.intrinsics.cy = (h - 1) / 2.0;
  return m;
}

TEST(CameraStreams, AnFpvStreamArrivesStampedWithThePoseAtCapture) {
  CaptureStream stream("fpv",
                       parseStreamSource("gst:videotestsrc is-live=true pattern=ball ! "
                                         "video/x-raw,width=640,height=480,framerate=30/1 ! "
                                         "videoconvert ! video/x-raw,format=BGR"),
                       healthOf(640, 480, false));
  MovingVehicle vehicle;
  CapturedFpvCamera camera(stream, modelOf(640, 480), vehicle);
  ASSERT_EQ(waitFor(stream, StreamState::kOk, 10.0).state, StreamState::kOk)
      << stream.status().reason;
  std::vector<gpa::link::FpvFrame> frames;
  const double t0 = vehicle.now();
  while (vehicle.now() - t0 < 2.0) {
    const double now = vehicle.now();
    auto f = camera.poll(now);
    if (f && f->t >= t0) {  // (a frame captured before the first poll has no pose before it)
      EXPECT_LE(f->t, now);
      EXPECT_LT(now - f->t, 0.25) << "a frame's age";
      frames.push_back(std::move(*f));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // the runtime's 100 Hz
  }
  // 30 Hz for 2 s; a busy machine may drop some (newest wins), never all.
  EXPECT_GE(frames.size(), 20u);
  EXPECT_LE(frames.size(), 62u);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].image.width, 640);
    EXPECT_EQ(frames[i].image.height, 480);
    EXPECT_EQ(frames[i].image.rgb.size(), 640u * 480u * 3u);
    // The pose at capture: x = t (1 m/s), to the 10 ms between the recorded poses.
    EXPECT_NEAR(frames[i].pose.position.x(), frames[i].t, 0.011) << i;
    if (i > 0) {
      EXPECT_GT(frames[i].t, frames[i - 1].t);
    }
  }
  const StreamStatus st = stream.status();
  EXPECT_EQ(st.state, StreamState::kOk);
  EXPECT_GT(st.rate_hz, 10.0);
  EXPECT_EQ(st.refused, 0) << st.reason;
  ASSERT_TRUE(st.age_ms.has_value());
  EXPECT_LT(*st.age_ms, 250.0);
}

// The white ball on black in 16 bits: videotestsrc draws in video-range luma (black 16, white 235
// of 255), which GRAY16_LE widens by 257 (0xff -> 0xffff): the background is 16 x 257 = 4112
// counts, the ball's centre 235 x 257 = 60395, which at a millimetre a count reach the depth image
// as 4.112 m and 60.395 m.
TEST(CameraStreams, ASixteenBitDepthStreamArrivesInMetres) {
  CaptureStream stream("depth",
                       parseStreamSource("gst:videotestsrc is-live=true pattern=ball ! "
                                         "video/x-raw,format=GRAY16_LE,width=320,height=240,"
                                         "framerate=30/1"),
                       healthOf(320, 240, true));
  MovingVehicle vehicle;
  CapturedDepthCamera camera(stream, modelOf(320, 240), 0.001, vehicle);
  ASSERT_EQ(waitFor(stream, StreamState::kOk, 10.0).state, StreamState::kOk)
      << stream.status().reason;
  int frames = 0;
  const double t0 = vehicle.now();
  while (vehicle.now() - t0 < 1.0) {
    const double now = vehicle.now();
    auto f = camera.poll(now);
    if (f && f->t >= t0) {  // (a frame captured before the first poll has no pose before it)
      ++frames;
      ASSERT_EQ(f->image.width, 320);
      ASSERT_EQ(f->image.height, 240);
      EXPECT_LE(f->t, now);
      EXPECT_NEAR(f->pose.position.x(), f->t, 0.011);
      int background = 0;
      float far = 0.0f;
      for (const float d : f->image.depth) {
        background += d == 4.112f ? 1 : 0;
        far = std::max(far, d);
      }
      EXPECT_GT(background, 320 * 240 / 2);
      EXPECT_FLOAT_EQ(far, 60.395f);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(frames, 10);
}

TEST(CameraStreams, AFrozenSourceIsDetected) {
  // SMPTE 100% bars do not move (the plain SMPTE pattern has a patch of noise): every frame is
  // the previous one, byte for byte.
  CaptureStream stream("fpv",
                       parseStreamSource("gst:videotestsrc is-live=true pattern=smpte100 ! "
                                         "video/x-raw,width=320,height=240,framerate=30/1 ! "
                                         "videoconvert ! video/x-raw,format=BGR"),
                       healthOf(320, 240, false));
  MovingVehicle vehicle;
  CapturedFpvCamera camera(stream, modelOf(320, 240), vehicle);
  const StreamStatus st = waitFor(stream, StreamState::kFrozen, 10.0);
  ASSERT_EQ(st.state, StreamState::kFrozen) << st.reason;
  EXPECT_NE(st.reason.find("the same image for"), std::string::npos) << st.reason;
  EXPECT_GE(st.refused, 20);
  // The first frame passed; none since.
  int taken = camera.poll(vehicle.now()) ? 1 : 0;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  taken += camera.poll(vehicle.now()) ? 1 : 0;
  EXPECT_LE(taken, 1);
  EXPECT_FALSE(camera.poll(vehicle.now()).has_value());
}

TEST(CameraStreams, BlankWrongSizeAndMissingSourcesAreNamed) {
  CaptureStream blank("fpv",
                      parseStreamSource("gst:videotestsrc is-live=true pattern=black ! "
                                        "video/x-raw,width=320,height=240,framerate=30/1 ! "
                                        "videoconvert ! video/x-raw,format=BGR"),
                      healthOf(320, 240, false));
  CaptureStream small("depth",
                      parseStreamSource("gst:videotestsrc is-live=true pattern=ball ! "
                                        "video/x-raw,format=GRAY16_LE,width=160,height=120,"
                                        "framerate=30/1"),
                      healthOf(320, 240, true));
  CaptureStream colour_for_depth(
      "depth",
      parseStreamSource("gst:videotestsrc is-live=true pattern=ball ! "
                        "video/x-raw,width=320,height=240,framerate=30/1 ! videoconvert ! "
                        "video/x-raw,format=BGR"),
      healthOf(320, 240, true));
  CaptureStream missing("fpv", parseStreamSource("gst:no_such_element_here ! videoconvert"),
                        healthOf(320, 240, false));
  StreamStatus st = waitFor(blank, StreamState::kBlank, 10.0);
  EXPECT_EQ(st.state, StreamState::kBlank) << st.reason;
  EXPECT_NE(st.reason.find("every pixel within"), std::string::npos) << st.reason;
  st = waitFor(small, StreamState::kWrongSize, 10.0);
  EXPECT_EQ(st.state, StreamState::kWrongSize) << st.reason;
  EXPECT_EQ(st.reason, "160 x 120, the rig says 320 x 240");
  st = waitFor(colour_for_depth, StreamState::kWrongFormat, 10.0);
  EXPECT_EQ(st.state, StreamState::kWrongFormat) << st.reason;
  EXPECT_NE(st.reason.find("a depth stream must be 16-bit single-channel"), std::string::npos);
  st = waitFor(missing, StreamState::kFailed, 10.0);
  EXPECT_EQ(st.state, StreamState::kFailed) << st.reason;
  EXPECT_NE(
      st.reason.find("cannot open gst:no_such_element_here ! videoconvert ! appsink drop=true "
                     "max-buffers=1 sync=false: the pipeline does not parse: no element "
                     "\"no_such_element_here\""),
      std::string::npos)
      << st.reason;
  EXPECT_EQ(checkGStreamerPipeline("videotestsrc ! fakesink"), "");
  EXPECT_FALSE(blank.take().has_value());
  EXPECT_FALSE(small.take().has_value());
}

TEST(CameraStreams, ASourceThatEndsIsReopened) {
  // 10 frames, then the end of the stream: reported, and the source is opened again a second
  // later (a camera unplugged and plugged in again).
  CaptureStream stream(
      "fpv",
      parseStreamSource("gst:videotestsrc is-live=true pattern=ball num-buffers=10 ! "
                        "video/x-raw,width=320,height=240,framerate=30/1 ! "
                        "videoconvert ! video/x-raw,format=BGR"),
      healthOf(320, 240, false));
  StreamStatus st = waitFor(stream, StreamState::kFailed, 10.0);
  ASSERT_EQ(st.state, StreamState::kFailed) << st.reason;
  EXPECT_NE(st.reason.find("the stream ended"), std::string::npos) << st.reason;
  const auto until = Clock::now() + std::chrono::seconds(10);
  while (stream.status().opens < 2 && Clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  EXPECT_GE(stream.status().opens, 2);
  EXPECT_GE(stream.status().frames, 10);
}

}  // namespace
