// One MCAP recording (server/files/mcap) written off the caller's threads: record() queues a
// message and returns at once; a writing thread of its own compresses and writes the chunks.
//
// The queue is bounded in bytes (queue_bytes). When the disk cannot keep up and the queue is full,
// the least important messages go first: the oldest queued FPV frames (Keep::kDropFirst), then
// depth frames and scene updates (kDroppable); state, inputs, events and replan statistics
// (kAlways) are never dropped (they are small: the queue may exceed its bound by them). Each drop
// is counted per channel and told through on_notice (at most every few seconds); a message's
// sequence number counts every message offered on its channel, so a reader sees the gaps.
//
// Crash safety: the writing thread closes a chunk at least every flush_interval_s, so a process
// killed mid-flight (kill -9) leaves a file that reads up to its last complete chunk, at most about
// that long before the end. A write error (a full disk) ends the writing: it is told, the file
// keeps what it has, and further messages are counted as dropped.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/files/mcap/mcap_records.hpp"
#include "server/files/mcap/mcap_writer.hpp"

namespace gpa::record {

enum class Keep { kAlways, kDroppable, kDropFirst };

struct RecordingChannel {
  std::string topic;
  std::string schema_name, schema;        // a JSON Schema (schema encoding "jsonschema")
  std::string message_encoding = "json";  // (the schema's encoding is "jsonschema")
  Keep keep = Keep::kAlways;
  mcap::StringMap metadata = {};
};

struct RecordingOptions {
  mcap::WriterOptions writer;
  std::size_t queue_bytes = 64u << 20;  // bytes of queued payloads before drops begin
  double flush_interval_s = 1.0;        // a chunk is closed at least this often
  // Offline (a simulated trial, whose clock can wait): record() waits for room instead of
  // dropping anything.
  bool wait_when_full = false;
};
std::string validate(const RecordingOptions& options);  // empty when valid, else what is wrong

struct ChannelCount {
  std::string topic;
  std::uint64_t written = 0, dropped = 0;
};

struct RecordingStats {
  std::filesystem::path path;
  std::vector<ChannelCount> channels;  // in the order given
  std::uint64_t messages = 0, dropped = 0;
  std::uint64_t bytes = 0;  // the file's size so far
  std::size_t queue_peak_bytes = 0;
  std::string error;    // the write error that ended writing, "" if none
  bool closed = false;  // summary and footer written
};

class Recording {
 public:
  // Creates the file and writes its header and the channels' definitions; throws mcap::McapError
  // naming the file. on_notice (called on the writing thread or in record()) hears of drops and
  // write errors.
  Recording(const std::filesystem::path& path, const RecordingOptions& options,
            std::vector<RecordingChannel> channels,
            std::function<void(const std::string&)> on_notice = {});
  ~Recording();  // close()
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  // Any thread. `channel`: an index into the channels given; log_time: the time the message
  // describes (ns since the epoch). A call after close() is ignored.
  void record(std::size_t channel, std::uint64_t log_time_ns, std::string payload);
  void attach(mcap::Attachment attachment);   // queued, never dropped
  void addMetadata(mcap::Metadata metadata);  // queued, never dropped

  RecordingStats stats() const;
  // Waits until everything queued so far is written (the benchmark's and the tests' pace).
  void drain();
  // Writes what is queued, then the summary and footer; returns the final counts. Idempotent.
  RecordingStats close();

 private:
  struct Item;
  void run();
  void write(Item& item);
  bool dropOne(Keep keep);  // the oldest queued message of that class (under mutex_)

  RecordingOptions options_;
  std::vector<RecordingChannel> channels_;
  std::function<void(const std::string&)> on_notice_;
  std::unique_ptr<mcap::McapWriter> writer_;  // the writing thread's, once it runs
  std::vector<std::uint16_t> channel_ids_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, idle_, room_;  // idle_: the queue ran empty; room_: it shrank
  bool writing_ = false;                        // the writing thread holds an item
  std::deque<Item> queue_[3];                   // by Keep
  std::uint64_t arrivals_ = 0;
  std::size_t queued_bytes_ = 0;
  std::vector<std::uint32_t> offered_;  // per channel: messages offered (their sequence numbers)
  RecordingStats stats_;
  double last_drop_notice_ = -1e9;
  bool closing_ = false, failed_ = false;
  std::thread thread_;
};

}  // namespace gpa::record
