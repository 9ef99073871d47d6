// A flight recording written off the caller's threads (server/onboard/record/recording): what a
// slow disk drops (FPV frames first, never state), that offline it waits instead, that a chunk
// reaches the file within the flush interval without a close (what a process killed mid-flight
// leaves), and a write error (a file size limit) told and survived. The files are read back with
// our checking reader.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "server/files/mcap/mcap_reader.hpp"
#include "server/onboard/record/recording.hpp"

namespace gpa::record {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

fs::path tempPath(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("gpa-test-recording-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir / name;
}

std::vector<RecordingChannel> channels() {
  return {{"/fpv/image", "foxglove.CompressedImage", "{}", "json", Keep::kDropFirst},
          {"/input/depth", "foxglove.RawImage", "{}", "json", Keep::kDroppable},
          {"/vehicle/state", "gpa.VehicleState", "{}", "json", Keep::kAlways}};
}

// Per topic: the sequence numbers found in the file, and the reader's verdict.
struct ReadBack {
  std::map<std::string, std::vector<std::uint32_t>> sequences;
  mcap::ScanResult scan;
};
ReadBack readBack(const fs::path& p) {
  ReadBack out;
  mcap::McapReader reader(p);
  std::map<std::uint16_t, std::string> topics;
  mcap::ScanVisitor v;
  v.channel = [&](const mcap::Channel& c) { topics[c.id] = c.topic; };
  v.message = [&](const mcap::Message& m) {
    out.sequences[topics[m.channel_id]].push_back(m.sequence);
  };
  out.scan = reader.scan(v);
  return out;
}

TEST(Recording, ASlowDiskDropsFpvFramesFirstAndNeverState) {
  // The "disk": a FIFO whose reader waits before it reads, so the writer's writes block.
  const fs::path fifo = tempPath("slow.fifo"), copy = tempPath("slow.mcap");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::atomic<bool> read_now{false};
  std::thread disk([&] {
    std::ifstream in(fifo, std::ios::binary);
    while (!read_now) std::this_thread::sleep_for(10ms);
    std::ofstream out(copy, std::ios::binary);
    out << in.rdbuf();
  });
  RecordingOptions o;
  o.queue_bytes = 256 * 1024;
  o.writer.chunk_size = 64 * 1024;
  o.writer.compression = mcap::Compression::kNone;
  std::vector<std::string> notices;
  std::mutex notices_mutex;
  {
    Recording r(fifo, o, channels(), [&](const std::string& n) {
      std::lock_guard lock(notices_mutex);
      notices.push_back(n);
    });
    const std::string frame(20000, 'f'), depth(30000, 'd'), state(300, 's');
    for (int i = 0; i < 300; ++i) {  // 15 MB of frames, far beyond the pipe and the queue
      r.record(0, 1000 + i, frame);
      if (i % 3 == 0) r.record(1, 1000 + i, depth);
      r.record(2, 1000 + i, state);
    }
    const RecordingStats before = r.stats();
    EXPECT_EQ(before.channels[2].dropped, 0u);
    EXPECT_GT(before.channels[0].dropped, 100u);  // most FPV frames: the queue holds ~12
    read_now = true;
    const RecordingStats s = r.close();
    EXPECT_TRUE(s.closed) << s.error;
    EXPECT_EQ(s.channels[2].written, 300u);
    EXPECT_EQ(s.channels[2].dropped, 0u);
    EXPECT_EQ(s.channels[0].written + s.channels[0].dropped, 300u);
    EXPECT_EQ(s.channels[1].written + s.channels[1].dropped, 100u);
    // FPV frames go before depth frames: a depth frame is dropped only with no FPV frame queued.
    EXPECT_GE(s.channels[0].dropped / 300.0, s.channels[1].dropped / 100.0);
  }
  disk.join();
  {
    std::lock_guard lock(notices_mutex);
    ASSERT_FALSE(notices.empty());
    EXPECT_NE(notices[0].find("not keeping up"), std::string::npos) << notices[0];
  }
  const ReadBack back = readBack(copy);
  ASSERT_FALSE(back.scan.fault) << mcap::describe(*back.scan.fault);
  // Every state message, its sequence numbers without a gap; the frames' show the drops.
  const std::vector<std::uint32_t>& state = back.sequences.at("/vehicle/state");
  ASSERT_EQ(state.size(), 300u);
  for (std::uint32_t i = 0; i < 300; ++i) EXPECT_EQ(state[i], i);
  // Depth frames push FPV frames out of the queue, never the other way round: a smaller share of
  // them is lost (how many of each the writer took before the disk blocked varies).
  const auto written = [&](const char* topic) {
    const auto it = back.sequences.find(topic);
    return it == back.sequences.end() ? 0.0 : static_cast<double>(it->second.size());
  };
  EXPECT_LT(written("/fpv/image"), 300.0);
  EXPECT_GE(written("/input/depth") / 100.0, written("/fpv/image") / 300.0);
}

TEST(Recording, OfflineItWaitsForTheDiskAndDropsNothing) {
  const fs::path fifo = tempPath("waiting.fifo"), copy = tempPath("waiting.mcap");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  std::thread disk([&] {  // a disk that starts late and then keeps up
    std::ifstream in(fifo, std::ios::binary);
    std::this_thread::sleep_for(300ms);
    std::ofstream out(copy, std::ios::binary);
    out << in.rdbuf();
  });
  RecordingOptions o;
  o.queue_bytes = 256 * 1024;
  o.writer.chunk_size = 64 * 1024;
  o.wait_when_full = true;
  RecordingStats s;
  {
    Recording r(fifo, o, channels());
    const std::string frame(20000, 'f');
    for (int i = 0; i < 200; ++i) r.record(0, 1000 + i, frame);  // 4 MB through a 256 KiB queue
    s = r.close();
  }
  disk.join();
  EXPECT_EQ(s.channels[0].written, 200u);
  EXPECT_EQ(s.dropped, 0u);
  EXPECT_LE(s.queue_peak_bytes, o.queue_bytes);
  const ReadBack back = readBack(copy);
  ASSERT_FALSE(back.scan.fault) << mcap::describe(*back.scan.fault);
  EXPECT_EQ(back.sequences.at("/fpv/image").size(), 200u);
}

TEST(Recording, AChunkReachesTheFileWithinTheFlushIntervalWithoutAClose) {
  const fs::path p = tempPath("flushed.mcap"), snapshot = tempPath("flushed-snapshot.mcap");
  RecordingOptions o;
  o.flush_interval_s = 0.2;
  Recording r(p, o, channels());
  for (int i = 0; i < 50; ++i) r.record(2, 1000 + i, std::string(100, 's'));
  std::this_thread::sleep_for(600ms);  // no close: the file as a killed process leaves it
  fs::copy_file(p, snapshot, fs::copy_options::overwrite_existing);
  const ReadBack back = readBack(snapshot);
  ASSERT_TRUE(back.scan.fault);
  EXPECT_NE(back.scan.fault->what.find("cut short"), std::string::npos) << back.scan.fault->what;
  EXPECT_EQ(back.sequences.at("/vehicle/state").size(), 50u);
  EXPECT_TRUE(r.close().closed);
  EXPECT_TRUE(readBack(p).scan.complete);
}

TEST(Recording, AWriteErrorIsToldAndTheRecordingKeepsWhatItHas) {
  const fs::path p = tempPath("limited.mcap");
  RecordingOptions o;
  o.writer.chunk_size = 16 * 1024;
  o.writer.compression = mcap::Compression::kNone;
  std::vector<std::string> notices;
  std::mutex m;
  // A file size limit of 200 KiB (SIGXFSZ ignored: the write fails with EFBIG instead).
  rlimit old{};
  getrlimit(RLIMIT_FSIZE, &old);
  struct sigaction ignore {
  }, previous{};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGXFSZ, &ignore, &previous);
  rlimit limit = old;
  limit.rlim_cur = 200 * 1024;
  setrlimit(RLIMIT_FSIZE, &limit);
  RecordingStats s;
  {
    Recording r(p, o, channels(), [&](const std::string& n) {
      std::lock_guard lock(m);
      notices.push_back(n);
    });
    for (int i = 0; i < 100; ++i) {
      r.record(2, 1000 + i, std::string(5000, 's'));
      r.drain();
    }
    s = r.close();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  sigaction(SIGXFSZ, &previous, nullptr);
  EXPECT_FALSE(s.closed);
  EXPECT_NE(s.error.find("write failed"), std::string::npos) << s.error;
  EXPECT_EQ(s.channels[2].written + s.channels[2].dropped, 100u);
  EXPECT_GT(s.channels[2].written, 20u);
  {
    std::lock_guard lock(m);
    ASSERT_FALSE(notices.empty());
    EXPECT_NE(notices.back().find("write failed"), std::string::npos) << notices.back();
  }
  // The file reads up to its last complete chunk.
  const ReadBack back = readBack(p);
  ASSERT_TRUE(back.scan.fault);
  EXPECT_GT(back.sequences.at("/vehicle/state").size(), 20u);
}

TEST(Recording, ABadPathOrOptionsThrowNamingThem) {
  EXPECT_THROW(Recording(tempPath("nowhere") / "x" / "y.mcap", {}, channels()), mcap::McapError);
  RecordingOptions bad;
  bad.flush_interval_s = 0.0;
  try {
    Recording r(tempPath("bad.mcap"), bad, channels());
    FAIL() << "bad options accepted";
  } catch (const mcap::McapError& e) {
    EXPECT_NE(std::string(e.what()).find("flush_interval_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace gpa::record
