// gpa-server's FPV stream (budget, tests/README.md: 640 x 480 JPEG to 8 viewers at 30 fps within
// one core in all). BM_FpvStream/<viewers>: one 640 x 480 FPV frame of the forest (rendered once,
// before the loop: a real drone's camera hands the image over) encoded as JPEG (quality 80, as
// gpa-server does), wrapped as a foxglove.CompressedImage message and published by an ApiServer
// on a loopback port to <viewers> WebSocket clients, each reading on its own thread; an
// iteration ends when every viewer has the frame. Process CPU time per frame (all threads: the
// encoder, the I/O thread and the viewers themselves) against 33.3 ms, one core at 30 fps.
// BM_FpvRender: the simulator's share, one FPV frame rendered on one thread (what gpa-server's
// video thread also spends, and a real camera does not).
#include <benchmark/benchmark.h>

#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <filesystem>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "bench/forest_world.hpp"
#include "common/poses.hpp"
#include "hardware/sim/renderer.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/onboard/api/api_server.hpp"
#include "server/onboard/session/jpeg.hpp"
#include "server/onboard/session/messages.hpp"

namespace {

namespace beast = boost::beast;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

// A viewer: connects, subscribes to channel 1 and counts the frames it reads until the server
// closes.
class Viewer {
 public:
  explicit Viewer(unsigned short port) : ws_(ioc_) {
    tcp::resolver resolver(ioc_);
    beast::get_lowest_layer(ws_).connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.set_option(websocket::stream_base::decorator([](websocket::request_type& req) {
      req.set(beast::http::field::sec_websocket_protocol, gpa::api::kSubprotocol);
    }));
    ws_.handshake("127.0.0.1", "/");
    beast::flat_buffer b;
    ws_.read(b);  // serverInfo
    b.clear();
    ws_.read(b);  // advertise
    ws_.text(true);
    ws_.write(
        net::buffer(std::string(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})")));
    thread_ = std::thread([this] {
      beast::error_code ec;
      for (;;) {
        beast::flat_buffer buffer;
        ws_.read(buffer, ec);
        if (ec) return;
        if (!ws_.got_text()) {
          ++frames;
          frames
              .notify_all();  // (the benchmark waits on it without spinning: spinning is CPU time)
        }
      }
    });
  }
  ~Viewer() { thread_.join(); }
  std::atomic<long> frames{0};

 private:
  net::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  std::thread thread_;
};

void BM_FpvStream(benchmark::State& state) {
  const gpa::sim::World w = gpa::bench::forest();
  const gpa::geometry::CameraModel fpv = gpa::eval::defaultFpvCamera();
  const gpa::link::RgbImage image =
      gpa::sim::renderFpv(w, fpv, gpa::test::poseAt({0.0, 0.0, 1.0}, 0.1));
  gpa::api::ApiServerConfig config;
  config.port = 0;
  config.web_root = std::filesystem::temp_directory_path();
  gpa::api::ApiServer server(config);
  const std::uint32_t channel =
      server.addChannel("/fpv/image", "json", "foxglove.CompressedImage", "{}");
  server.start();
  std::vector<std::unique_ptr<Viewer>> viewers;
  for (long i = 0; i < state.range(0); ++i)
    viewers.push_back(std::make_unique<Viewer>(server.port()));
  while (server.subscriberCount(channel) < viewers.size()) std::this_thread::yield();
  long sent = 0;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const std::string jpeg = gpa::session::encodeJpeg(image, 80);
    std::string message =
        gpa::session::compressedImageJson(static_cast<std::uint64_t>(sent), "fpv", jpeg);
    bytes = message.size();
    server.publish(channel, static_cast<std::uint64_t>(sent), std::move(message));
    ++sent;
    for (const auto& v : viewers) {  // every viewer has it
      for (long seen = v->frames; seen < sent; seen = v->frames) v->frames.wait(seen);
    }
  }
  state.counters["message_kB"] = static_cast<double>(bytes) / 1024.0;
  server.stop();  // closes the viewers' connections: their threads end
  viewers.clear();
}

void BM_FpvRender(benchmark::State& state) {
  const gpa::sim::World w = gpa::bench::forest();
  const gpa::geometry::CameraModel fpv = gpa::eval::defaultFpvCamera();
  const gpa::geometry::Pose pose = gpa::test::poseAt({0.0, 0.0, 1.0}, 0.1);
  gpa::sim::RenderConfig one;
  one.threads = 1;
  for (auto _ : state)
    benchmark::DoNotOptimize(gpa::sim::renderFpv(w, fpv, pose, {}, one).rgb.data());
}

}  // namespace

BENCHMARK(BM_FpvStream)
    ->Arg(1)
    ->Arg(8)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();
BENCHMARK(BM_FpvRender)->Unit(benchmark::kMillisecond)->UseRealTime();
