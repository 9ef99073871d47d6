// gpa-server's flight recording (budget, tests/README.md: under 5 % of a core for a live flight).
// BM_RecordFlightSecond/<compression>: one second of a live flight's messages, as gpa-server
// records them, through a Recording (server/onboard/record: the producer's copy into the queue
// and the writing thread's compression and write): FPV frames at 30 Hz (a 640 x 480 JPEG of the
// forest, quality 80, as a foxglove.CompressedImage, with its annotations), depth frames at the
// camera's 10 Hz (320 x 240 of the forest, D435-like noise, as a 16UC1 foxglove.RawImage, with its
// pose), the vehicle state and setpoint at the 100 Hz control rate, /vehicle/state and /tf at
// 50 Hz, gaze at 120 Hz, throttle at 50 Hz, 17 replans' statistics, 2 scene updates and a metrics
// message. The images are rendered and encoded once, before the loop (a real drone's cameras hand
// them over); each iteration waits until the second is on disk. Process CPU time per flight
// second (both threads): 50 ms is 5 % of a core. Counters: bytes_per_min (the file's growth per
// minute of flight) and MB_per_s_in (the messages' size).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "bench/forest_world.hpp"
#include "common/poses.hpp"
#include "hardware/sim/renderer.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/onboard/record/recording.hpp"
#include "server/onboard/session/jpeg.hpp"
#include "server/onboard/session/messages.hpp"

namespace {

using namespace gpa;

struct Stream {
  std::size_t channel;
  int per_second;
  std::vector<std::string> payloads;  // cycled through
};

// One second of a flight's messages, by channel (the recording's channels in the same order).
struct FlightSecond {
  std::vector<record::RecordingChannel> channels;
  std::vector<Stream> streams;
  std::size_t bytes = 0;
};

FlightSecond flightSecond() {
  FlightSecond f;
  const sim::World w = bench::forest();
  const geometry::Pose pose = test::poseAt({0.0, 0.0, 1.0}, 0.1);
  const geometry::CameraModel fpv = eval::defaultFpvCamera();
  const geometry::CameraModel depth_camera = eval::defaultDepthCamera();
  const std::string jpeg = session::encodeJpeg(sim::renderFpv(w, fpv, pose), 80);
  auto add = [&](const char* topic, record::Keep keep, int rate, std::vector<std::string> p) {
    f.channels.push_back({topic, "bench", "{}", "json", keep});
    f.streams.push_back({f.channels.size() - 1, rate, std::move(p)});
  };
  // Distinct frames (the noise differs), so the compressor meets new data every time.
  std::vector<std::string> depth, fpv_frames;
  for (int i = 0; i < 10; ++i) {
    const geometry::DepthImage d =
        sim::renderDepth(w, depth_camera, pose, eval::defaultDepthNoise(), 100 + i);
    std::vector<std::uint16_t> mm(d.depth.size());
    for (std::size_t k = 0; k < mm.size(); ++k)
      mm[k] = static_cast<std::uint16_t>(std::lround(std::max(0.0f, d.depth[k]) * 1000.0f));
    depth.push_back(session::rawImage16Json(1'000'000'000ull * i, "depth", d.width, d.height, mm));
  }
  std::mt19937 rng(5);
  for (int i = 0; i < 30; ++i) {
    std::string j = jpeg;  // a JPEG's entropy-coded bytes differ from frame to frame
    for (std::size_t k = 600; k < j.size(); k += 1 + rng() % 7) j[k] = static_cast<char>(rng());
    fpv_frames.push_back(session::compressedImageJson(33'000'000ull * i, "fpv", j));
  }
  session::VehicleSampleMessage v;
  v.t = 12.34;
  v.p = {3.1, -0.4, 1.2};
  v.v = {1.5, 0.1, 0.0};
  session::SetpointMessage s;
  s.t = 12.34;
  s.p = v.p;
  s.v = v.v;
  add("/fpv/image", record::Keep::kDropFirst, 30, fpv_frames);
  add("/fpv/annotations", record::Keep::kDroppable, 30, {std::string(2200, 'a')});
  add("/input/depth", record::Keep::kDroppable, 10, depth);
  add("/input/depth_pose", record::Keep::kAlways, 10,
      {session::poseInFrameJson(1, 12.3, 12.35, "world", v.p, Eigen::Quaterniond::Identity())});
  add("/input/vehicle", record::Keep::kAlways, 100, {session::vehicleSampleJson(1, v)});
  add("/output/setpoint", record::Keep::kAlways, 100, {session::setpointJson(1, s)});
  add("/vehicle/state", record::Keep::kAlways, 50, {std::string(420, 's')});
  add("/tf", record::Keep::kAlways, 50, {std::string(230, 't')});
  add("/input/gaze", record::Keep::kAlways, 120,
      {session::inputGazeJson(1, 12.3, 12.35, 320.5, 240.25, 0.97, "browser")});
  add("/input/throttle", record::Keep::kAlways, 50,
      {session::inputThrottleJson(1, 12.3, 12.35, 0.8)});
  add("/plan/stats", record::Keep::kAlways, 17, {std::string(900, 'p')});
  add("/scene", record::Keep::kDroppable, 2, {std::string(60000, 'c')});
  add("/session/metrics", record::Keep::kAlways, 1, {std::string(700, 'm')});
  for (const Stream& st : f.streams)
    for (int i = 0; i < st.per_second; ++i) f.bytes += st.payloads[i % st.payloads.size()].size();
  return f;
}

void BM_RecordFlightSecond(benchmark::State& state) {
  const FlightSecond second = flightSecond();
  record::RecordingOptions options;
  options.writer.compression = static_cast<mcap::Compression>(state.range(0));
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("gpa-bench-record-" + std::to_string(getpid()));
  std::uint64_t bytes_before = 0, seconds = 0;
  {
    record::Recording recording(path, options, second.channels);
    bytes_before = recording.stats().bytes;
    std::uint64_t t = 0;
    for (auto _ : state) {
      // The streams interleaved through the second, as they come.
      for (int slot = 0; slot < 600; ++slot) {
        for (const Stream& st : second.streams) {
          if (slot * st.per_second / 600 == (slot + 1) * st.per_second / 600) continue;
          const int i = slot * st.per_second / 600;
          recording.record(st.channel, t + slot * 1'666'667ull,
                           st.payloads[i % st.payloads.size()]);
        }
      }
      recording.drain();
      t += 1'000'000'000ull;
      ++seconds;
    }
    const record::RecordingStats s = recording.close();
    state.counters["bytes_per_min"] =
        static_cast<double>(s.bytes - bytes_before) / static_cast<double>(seconds) * 60.0;
    if (s.dropped) state.SkipWithError("the recording dropped messages");
  }
  state.counters["MB_per_s_in"] = static_cast<double>(second.bytes) / 1e6;
  std::filesystem::remove(path);
}

}  // namespace

BENCHMARK(BM_RecordFlightSecond)
    ->Arg(static_cast<int>(gpa::mcap::Compression::kZstd))
    ->Arg(static_cast<int>(gpa::mcap::Compression::kLz4))
    ->Arg(static_cast<int>(gpa::mcap::Compression::kNone))
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
