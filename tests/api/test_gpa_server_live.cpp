// gpa-server live, in real time (label live; ctest runs them one at a time, and not
// under the sanitizers, whose slowdown is not the server's): FPV frames that OpenCV decodes,
// arriving at 25 fps or more; a pilot who flies the racing course over the network by gaze and
// throttle and passes its rings; and eight viewers plus one client that never reads while that
// pilot's replan rate holds; and --fast running the clock ahead of the wall clock.
//
// The pilot is the simulator's gaze operator (hardware/sim/operators) run in the test process:
// it sees the drone only through /vehicle/state and speaks only the protocol, as a person at the
// console with an eye tracker would.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hardware/sim/operators.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/base64.hpp"
#include "tests/common/foxglove_client.hpp"
#include "tests/common/gpa_plan_runner.hpp"
#include "tests/common/network_pilot.hpp"

namespace gpa::app {
namespace {

using nlohmann::json;
using test::base64Decode;
using test::FoxgloveClient;
using test::NetworkPilot;

constexpr const char* kToken = "live-token";

GpaAppConfig liveConfig() {
  GpaAppConfig c;
  c.api.port = 0;
  c.api.web_root =
      std::filesystem::temp_directory_path() / ("gpa_live_web_" + std::to_string(::getpid()));
  std::filesystem::create_directories(c.api.web_root);
  std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
  c.pilot_token = kToken;
  c.scenario = "racing";
  return c;
}

// --fast: the simulation clock is not paced to the wall clock (the drone hovers and nobody
// watches, so a second of wall time carries several of the flight's).
TEST(GpaServerLive, FastModeRunsTheClockAheadOfTheWallClock) {
  GpaAppConfig c = liveConfig();
  c.session.realtime = false;
  GpaApp app(c);
  app.start();
  const auto t0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const session::SessionStatus s = app.session().status();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  app.stop();
  std::printf("--fast: %.1f s of flight in %.2f s\n", s.t, wall);
  EXPECT_EQ(s.state, session::RunState::kRunning);
  EXPECT_GT(s.t, 2.0 * wall);
}

TEST(GpaServerLive, FpvFramesDecodeAtTwentyFiveFramesASecondOrMore) {
  GpaApp app(liveConfig());
  app.start();
  FoxgloveClient viewer(app.port());
  viewer.subscribe("/fpv/image");
  viewer.subscribe("/fpv/annotations");
  ASSERT_TRUE(viewer.untilTopic("/fpv/image"));  // the stream has begun
  int frames = 0, annotations = 0, decoded = 0;
  std::uint64_t last_stamp = 0;
  bool increasing = true;
  const auto t0 = std::chrono::steady_clock::now();
  const auto window = std::chrono::seconds(4);
  while (std::chrono::steady_clock::now() - t0 < window) {
    const auto in = viewer.next(std::chrono::milliseconds(500));
    if (!in || in->text) continue;
    if (in->topic == "/fpv/annotations") {
      ++annotations;
      EXPECT_TRUE(json::parse(in->payload).contains("circles"));
      continue;
    }
    if (in->topic != "/fpv/image") continue;
    ++frames;
    increasing = increasing && in->timestamp > last_stamp;
    last_stamp = in->timestamp;
    const json image = json::parse(in->payload);
    EXPECT_EQ(image["format"], "jpeg");
    EXPECT_EQ(image["frame_id"], "fpv");
    EXPECT_EQ(image["timestamp"]["sec"].get<std::uint64_t>() * 1000000000ull +
                  image["timestamp"]["nsec"].get<std::uint64_t>(),
              in->timestamp);
    if (frames % 10 == 1) {  // every tenth frame through OpenCV's decoder
      const std::string bytes = base64Decode(image["data"].get<std::string>());
      const cv::Mat m =
          cv::imdecode(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), cv::IMREAD_COLOR);
      ASSERT_FALSE(m.empty()) << "OpenCV could not decode frame " << frames;
      EXPECT_EQ(m.cols, 640);
      EXPECT_EQ(m.rows, 480);
      ++decoded;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double fps = frames / seconds;
  std::printf("FPV: %d frames in %.2f s = %.1f fps (%d decoded), %d annotation messages\n", frames,
              seconds, fps, decoded, annotations);
  EXPECT_GE(fps, 25.0);
  EXPECT_GE(annotations, frames * 9 / 10);
  EXPECT_TRUE(increasing);
  EXPECT_GT(decoded, 5);
}

TEST(GpaServerLive, PilotFliesTheRacingCourseByGazeAndThrottleAndPassesRings) {
  GpaApp app(liveConfig());
  app.start();
  const sim::Scenario scenario = sim::loadScenario("racing");
  NetworkPilot pilot(app.port(), scenario, kToken);
  const auto t0 = std::chrono::steady_clock::now();
  while (pilot.passed() < 3 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(45)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  // The server's own count: its status is refreshed ten times a second, so it may trail the
  // "passed" event the pilot has just read by a tick or so.
  session::SessionStatus s = app.session().status();
  for (int i = 0; i < 20 && s.passed < pilot.passed(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    s = app.session().status();
  }
  std::printf(
      "pilot: %d passed, %d missed, %d collisions in %.1f s of flight, %d replans, %ld overruns\n",
      pilot.passed(), pilot.missed(), pilot.collisions(), s.t, s.replans, s.overruns);
  EXPECT_GE(pilot.passed(), 3);
  EXPECT_EQ(pilot.missed(), 0);
  EXPECT_EQ(pilot.collisions(), 0);
  EXPECT_EQ(pilot.errors(), 0);
  EXPECT_GE(s.passed, 3);  // the server's own count agrees

  // A replan of this flight, saved through the service, is the same plan when gpa-plan solves it.
  FoxgloveClient instructor(app.port());
  const auto saved = instructor.call("save_snapshot");
  ASSERT_TRUE(saved.ok) << saved.error;
  const json& r = saved.response;
  ASSERT_EQ(r["status"], "planned") << r.dump();
  const std::string problem = r["problem"].get<std::string>();
  const test::PlanRun run = test::runCommand(GPA_PLAN_EXE, "'" + problem + "'");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const json replayed = json::parse(run.out);
  ASSERT_EQ(replayed["status"], "planned");
  // What the online plan and the replay say of the intent (printed when they differ).
  const std::string both =
      "online: target " + r["local_target"].dump() + " path " + r["path"].dump() + " iterations " +
      r["iterations"].dump() + " searched " + r["searched_legs"].dump() + "\nreplay: target " +
      replayed["intent"]["local_target"].dump() + " path " + replayed["intent"]["path"].dump() +
      " iterations " + replayed["plan"].value("iterations", json()).dump() + " searched " +
      replayed.value("searched_legs", json()).dump();
  SCOPED_TRACE(both);
  const traj::Trajectory online = test::trajectoryFrom(json{{"pieces", r["pieces"]}});
  const traj::Trajectory offline = test::trajectoryFrom(replayed["plan"]);
  ASSERT_EQ(offline.pieceCount(), online.pieceCount());
  double worst = 0.0;
  for (int i = 0; i < online.pieceCount(); ++i) {
    worst = std::max(worst, std::abs(online.piece(i).duration - offline.piece(i).duration));
    worst =
        std::max(worst, (online.piece(i).coeffs - offline.piece(i).coeffs).cwiseAbs().maxCoeff());
  }
  std::printf("snapshot %s: %d pieces, largest difference %.3g\n", problem.c_str(),
              online.pieceCount(), worst);
  EXPECT_LE(worst, 1e-9);
  std::filesystem::remove(problem);
  std::filesystem::remove(r["depth"].get<std::string>());
  std::filesystem::remove(r["voxels"].get<std::string>());
}

TEST(GpaServerLive, EightViewersAndOneClientThatNeverReadsLeaveThePilotsReplanRate) {
  GpaApp app(liveConfig());
  app.start();
  const sim::Scenario scenario = sim::loadScenario("racing");
  NetworkPilot pilot(app.port(), scenario, kToken);
  // Replans a second, from the session's own count, over a window of the flight.
  auto replanRate = [&](double seconds) {
    const session::SessionStatus a = app.session().status();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
    const session::SessionStatus b = app.session().status();
    return (b.replans - a.replans) / std::max(1e-9, b.t - a.t);
  };
  std::this_thread::sleep_for(std::chrono::seconds(3));  // take-off
  const double alone = replanRate(5.0);

  const std::vector<std::string> everything = {
      "/fpv/image",       "/fpv/annotations", "/tf", "/scene", "/vehicle/state", "/plan/stats",
      "/session/metrics", "/session/events"};
  std::atomic<bool> quit{false};
  std::vector<std::atomic<long>> frames(8);
  std::vector<std::thread> viewers;
  for (int i = 0; i < 8; ++i) {
    viewers.emplace_back([&, i] {
      FoxgloveClient v(app.port());
      for (const auto& topic : everything) v.subscribe(topic);
      while (!quit) {
        const auto in = v.next(std::chrono::milliseconds(200));
        if (in && !in->text && in->topic == "/fpv/image") ++frames[static_cast<std::size_t>(i)];
      }
    });
  }
  FoxgloveClient idle(app.port());
  for (const auto& topic : everything) idle.subscribe(topic);  // ... and never reads again
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const auto f0 = [&] {
    std::vector<long> n;
    for (auto& f : frames) n.push_back(f);
    return n;
  }();
  const auto wall0 = std::chrono::steady_clock::now();
  const double watched = replanRate(5.0);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  quit = true;
  for (auto& v : viewers) v.join();
  double slowest = 1e9;
  for (std::size_t i = 0; i < frames.size(); ++i)
    slowest = std::min(slowest, (frames[i] - f0[i]) / wall);
  const api::ApiServerStats stats = app.api().stats();
  std::printf(
      "replans: %.1f Hz alone, %.1f Hz with 8 viewers and an idle client; slowest viewer %.1f fps; "
      "%zu frames dropped\n",
      alone, watched, slowest, stats.frames_dropped);
  EXPECT_GE(alone, 5.0);  // the depth camera's 10 Hz drives the replans, less the hovers
  EXPECT_GE(watched, 0.8 * alone);
  EXPECT_GE(slowest, 15.0);
  EXPECT_GT(stats.frames_dropped, 0u);  // the idle client's queue is bounded: it lost frames
  EXPECT_EQ(pilot.errors(), 0);
  EXPECT_EQ(pilot.collisions(), 0);
}

// A volunteer's practice run through the training services: the network pilot flies racing to its
// end (every ring, then the goal), the flight ends by itself, and the run is recorded: the row
// (finished, every ring passed, a finish time within the flight), the "training" event, the CSV.
TEST(GpaServerLive, APracticeRunOfRacingFlownToItsEndIsRecorded) {
  GpaAppConfig c = liveConfig();
  c.results_dir =
      std::filesystem::temp_directory_path() / ("gpa_live_training_" + std::to_string(::getpid()));
  std::filesystem::remove_all(c.results_dir);
  GpaApp app(c);
  app.start();
  FoxgloveClient instructor(app.port());
  const auto begun = instructor.call("training_begin",
                                     R"({"volunteer":"live-1","scenario":"racing","intent":"gaze",)"
                                     R"("perception_aware":true,"practice":1,"trials":1})");
  ASSERT_TRUE(begun.ok) << begun.error;
  const auto next = instructor.call("training_next");
  ASSERT_TRUE(next.ok) << next.error;
  const sim::Scenario scenario = sim::loadScenario("racing");
  NetworkPilot pilot(app.port(), scenario, kToken);
  json last;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(130)) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const auto status = instructor.call("training_status");
    ASSERT_TRUE(status.ok) << status.error;
    if (!status.response["last"].is_null()) {
      last = status.response["last"];
      EXPECT_EQ(status.response["running"], false);
      EXPECT_EQ(status.response["practice_done"], 1);
      EXPECT_EQ(status.response["next"], json::parse(R"({"phase":"trial","index":1})"));
      break;
    }
  }
  const session::SessionStatus s = app.session().status();
  std::printf(
      "training run: %s\n%d passed, %d missed, %d collisions, %.1f s of flight, %ld overruns\n",
      last.dump().c_str(), pilot.passed(), pilot.missed(), pilot.collisions(), s.t, s.overruns);
  ASSERT_FALSE(last.is_null()) << "the run was not recorded";
  EXPECT_EQ(last["volunteer"], "live-1");
  EXPECT_EQ(last["phase"], "practice");
  EXPECT_EQ(last["index"], 1);
  EXPECT_EQ(last["end"], "finished");
  EXPECT_EQ(last["total"], static_cast<int>(scenario.course.size()));
  EXPECT_EQ(last["passed"], last["total"]);
  EXPECT_EQ(last["success_rate"], 1.0);
  ASSERT_TRUE(last["finish_time_s"].is_number());
  EXPECT_GT(last["finish_time_s"].get<double>(), 0.0);
  EXPECT_LE(last["finish_time_s"].get<double>(), last["sim_time_s"].get<double>());
  EXPECT_NEAR(last["sim_time_s"].get<double>(), last["finish_time_s"].get<double>() + 0.5,
              0.15);  // ended 0.5 s after
  EXPECT_EQ(last["collisions"], 0);
  EXPECT_TRUE(last["mean_speed_mps"].is_number());
  EXPECT_EQ(s.state, session::RunState::kFinished);
  EXPECT_EQ(s.end, "finished");
  EXPECT_EQ(pilot.errors(), 0);

  const auto csv = test::httpGet(app.port(), "/training/results.csv?volunteer=live-1");
  EXPECT_EQ(csv.result_int(), 200);
  const std::string body = csv.body();
  const std::string row_start = "live-1,racing,gaze,true,practice,1,finished," +
                                last["started_at"].get<std::string>() + ",1.0,";
  EXPECT_NE(body.find("\r\n" + row_start), std::string::npos) << body;
  const auto results = instructor.call("training_results", R"({"volunteer":"live-1"})");
  ASSERT_TRUE(results.ok);
  EXPECT_EQ(results.response["csv"], body);
  ASSERT_EQ(results.response["rows"].size(), 1u);
  EXPECT_EQ(results.response["rows"][0], last);
  std::filesystem::remove_all(c.results_dir);
}

}  // namespace
}  // namespace gpa::app

namespace gpa::app {
namespace {

// A bench rig for GStreamer's test sources: 320 x 240 cameras at 30 Hz (not the simulator's
// 640 x 480 FPV camera, so its frames are told apart from rendered ones).
std::filesystem::path benchRig() {
  const std::filesystem::path file = std::filesystem::temp_directory_path() /
                                     ("gpa_bench_rig_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << R"({"name": "bench",
    "depth": {"intrinsics": {"width": 320, "height": 240, "fx": 193.6, "fy": 193.6, "cx": 159.5, "cy": 119.5},
              "T_body_camera": {"translation": [0, 0, 0], "rotation_wxyz": [0.5, -0.5, 0.5, -0.5]},
              "rate_hz": 30, "unit_m": 0.001},
    "fpv": {"intrinsics": {"width": 320, "height": 240, "fx": 190, "fy": 190, "cx": 159.5, "cy": 119.5},
            "T_body_camera": {"translation": [0, 0.02, 0.03], "rotation_wxyz": [0.5, -0.5, 0.5, -0.5]},
            "rate_hz": 30}})";
  return file;
}

const char* const kBallFpv =
    "gst:videotestsrc is-live=true pattern=ball ! video/x-raw,width=320,height=240,framerate=30/1 "
    "! videoconvert ! video/x-raw,format=BGR";
const char* const kBallDepth =
    "gst:videotestsrc is-live=true pattern=ball ! "
    "video/x-raw,format=GRAY16_LE,width=320,height=240,framerate=30/1";

// Gaze at the image's centre and some throttle, 50 times a second, from the pilot connection.
// stop() it before the server stops: a connection the server closes while the pilot is still
// flying is a test failure (named), never an exception escaping the pilot's thread.
class SteadyPilot {
 public:
  explicit SteadyPilot(unsigned short port) : client_(port, std::string("/?token=") + kToken) {
    gaze_ = client_.advertise("/operator/gaze", "gpa.GazeInput");
    throttle_ = client_.advertise("/operator/throttle", "gpa.ThrottleInput");
    thread_ = std::thread([this] {
      try {
        while (!quit_) {
          client_.publish(gaze_, json{{"u", 0.5}, {"v", 0.5}, {"confidence", 1.0}}.dump());
          client_.publish(throttle_, json{{"value", 0.4}}.dump());
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
        }
      } catch (const std::exception& e) {
        ADD_FAILURE() << "the pilot's connection failed while flying: " << e.what();
      }
    });
  }
  ~SteadyPilot() { stop(); }
  void stop() {
    quit_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  FoxgloveClient client_;
  std::uint32_t gaze_ = 0, throttle_ = 0;
  std::thread thread_;
  std::atomic<bool> quit_{false};
};

// --fpv and --depth from GStreamer's test sources: the console's video is the camera's (its size,
// its black background), and replans map the camera's 16-bit depth frames, each one's age from
// its capture reported in /plan/stats.
TEST(GpaServerLive, RealCamerasFeedTheVideoAndTheReplans) {
  GpaAppConfig c = liveConfig();
  c.cameras.rig = benchRig();
  c.cameras.fpv = kBallFpv;
  c.cameras.depth = kBallDepth;
  GpaApp app(c);
  app.start();
  FoxgloveClient viewer(app.port());
  viewer.subscribe("/fpv/image");
  viewer.subscribe("/plan/stats");
  SteadyPilot pilot(app.port());
  int frames = 0, decoded = 0, replans = 0, mapped = 0, unsummed = 0;
  std::vector<double> depth_ages;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    const auto in = viewer.next(std::chrono::milliseconds(500));
    if (!in || in->text) continue;
    if (in->topic == "/plan/stats") {
      ++replans;
      const json stats = json::parse(in->payload);
      depth_ages.push_back(stats["depth_age_ms"].get<double>());
      // The CPU time by stage adds up to the replan's.
      const double esdf = stats["esdf_cpu_ms"].get<double>();
      const double stages =
          esdf + stats["intent_cpu_ms"].get<double>() + stats["optimize_cpu_ms"].get<double>();
      if (std::abs(stages - stats["cpu_ms"].get<double>()) > 1e-9) ++unsummed;
      if (esdf > 0.0) ++mapped;
      continue;
    }
    if (in->topic != "/fpv/image") continue;
    ++frames;
    if (frames % 10 == 1) {
      const json image = json::parse(in->payload);
      const std::string bytes = base64Decode(image["data"].get<std::string>());
      const cv::Mat m =
          cv::imdecode(std::vector<std::uint8_t>(bytes.begin(), bytes.end()), cv::IMREAD_GRAYSCALE);
      ASSERT_FALSE(m.empty());
      EXPECT_EQ(m.cols, 320);  // the camera's, not the renderer's 640 x 480
      EXPECT_EQ(m.rows, 240);
      EXPECT_LT(cv::mean(m)[0], 40.0);  // the black background, the white ball
      ++decoded;
    }
  }
  pilot.stop();
  const json cameras = camerasJson(app.session().config());
  app.stop();
  std::sort(depth_ages.begin(), depth_ages.end());
  const double median_age = depth_ages.empty() ? -1.0 : depth_ages[depth_ages.size() / 2];
  std::printf(
      "real cameras: %d FPV frames in 5 s (%d decoded), %d replans, depth age median %.1f "
      "ms\ncameras: %s\n",
      frames, decoded, replans, median_age, cameras.dump().c_str());
  EXPECT_GE(frames, 50);  // 30 Hz for 5 s, a busy machine dropping some
  EXPECT_GT(decoded, 3);
  EXPECT_GE(replans, 5);
  EXPECT_EQ(unsummed, 0);
  EXPECT_GT(mapped, 0);
  EXPECT_GT(median_age, 0.0);  // stamped at capture, before the replan
  EXPECT_LT(median_age, 500.0);
  EXPECT_EQ(cameras["depth"]["state"], "ok") << cameras.dump();
  EXPECT_EQ(cameras["fpv"]["state"], "ok") << cameras.dump();
  EXPECT_GT(cameras["depth"]["frames"].get<int>(), 50);
}

// A frozen depth stream (SMPTE 100% bars do not move) is a "camera" event naming it, and no
// replan maps it: with gaze and throttle fresh, the drone does not fly on it.
TEST(GpaServerLive, AFrozenDepthCameraIsToldAndNotFlownOn) {
  GpaAppConfig c = liveConfig();
  c.cameras.rig = benchRig();
  c.cameras.depth =
      "gst:videotestsrc is-live=true pattern=smpte100 ! "
      "video/x-raw,format=GRAY16_LE,width=320,height=240,framerate=30/1";
  GpaApp app(c);
  app.start();
  FoxgloveClient viewer(app.port());
  viewer.subscribe("/session/events");
  viewer.subscribe("/plan/stats");
  SteadyPilot pilot(app.port());
  std::string frozen;
  int replans = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::steady_clock::now() - t0 < std::chrono::seconds(4)) {
    const auto in = viewer.next(std::chrono::milliseconds(500));
    if (!in || in->text) continue;
    if (in->topic == "/plan/stats") ++replans;
    if (in->topic != "/session/events") continue;
    const json e = json::parse(in->payload);
    if (e["kind"] == "camera" &&
        e["message"].get<std::string>().find("frozen") != std::string::npos)
      frozen = e["message"];
  }
  pilot.stop();
  const json cameras = camerasJson(app.session().config());
  const session::SessionStatus s = app.session().status();
  app.stop();
  std::printf("frozen depth: \"%s\", %d replans, mode %s\n", frozen.c_str(), replans,
              runtime::toString(s.mode));
  EXPECT_NE(frozen.find("depth camera (gst:videotestsrc"), std::string::npos) << frozen;
  EXPECT_NE(frozen.find("frozen: the same image for"), std::string::npos) << frozen;
  EXPECT_EQ(cameras["depth"]["state"], "frozen");
  EXPECT_EQ(cameras["fpv"]["source"], "sim");
  EXPECT_LE(replans, 1);  // at most the first frame, before the repeats began
  EXPECT_NE(s.mode, runtime::Mode::kFlying);
}

TEST(GpaServerLive, CameraOptionsAreCheckedAtStart) {
  auto error = [](const CameraOptions& o) -> std::string {
    GpaAppConfig c = liveConfig();
    c.cameras = o;
    try {
      GpaApp app(c);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error({.rig = {}, .fpv = kBallFpv, .depth = "sim"}),
            "--fpv: a real camera needs its rig (--rig FILE: its intrinsics and T_body_camera)");
  EXPECT_NE(error({.rig = "/nonexistent/rig.json", .fpv = "sim", .depth = "sim"})
                .find("--rig: /nonexistent/rig.json: cannot be read"),
            std::string::npos);
  EXPECT_NE(error({.rig = benchRig(), .fpv = "sim", .depth = "gst:v4l2srcc ! videoconvert"})
                .find("--depth: the pipeline does not parse: no element \"v4l2srcc\""),
            std::string::npos);
  EXPECT_EQ(error({.rig = benchRig(), .fpv = "usb0", .depth = "sim"}),
            "--fpv: \"usb0\": expected sim, v4l2:/dev/videoN or gst:PIPELINE");
}

}  // namespace
}  // namespace gpa::app
