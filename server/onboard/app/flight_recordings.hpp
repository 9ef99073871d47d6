// gpa-server's flight recordings: every flight that runs is recorded into one MCAP file of the
// recordings folder, from its start (Session::onFlightStarted) until it is over
// (onFlightClosed): every channel the server publishes, the latched ones (camera calibration,
// static transforms) at the start, what the planner consumed (session/input_taps.hpp), metadata
// (the session, the volunteer when a training program runs, the result) and attachments (the
// scenario and planner config files). A recording is closed (summary, footer) on a thread of its
// own, never on the control thread; the finished ones are listed with their per-channel counts
// (the `recordings` service) and downloadable (GET /recordings/download?file=NAME).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/files/mcap/mcap_records.hpp"
#include "server/onboard/record/recording.hpp"

namespace gpa::app {

// A wall-clock time (ns since the epoch) in UTC, through strftime's `format`.
std::string utcText(std::uint64_t ns, const char* format);

struct RecordingInfo {
  std::string file;  // the name in the recordings folder
  int flight = 0;
  std::string scenario;
  std::uint64_t started_at_ns = 0;
  bool active = false;  // still being written
  record::RecordingStats stats;
};

class FlightRecordings {
 public:
  // dir: the recordings folder (created on the first flight). notice: told of saved recordings,
  // drops and errors (any thread).
  FlightRecordings(std::filesystem::path dir, record::RecordingOptions options,
                   std::function<void(const std::string&)> notice);
  ~FlightRecordings();  // closes the open recording; waits for the ones closing
  FlightRecordings(const FlightRecordings&) = delete;
  FlightRecordings& operator=(const FlightRecordings&) = delete;

  // The channels of every recording, set before the first flight; the index is record()'s.
  // latched: the channel's message so far, written at each recording's start (its time: the
  // start); record() on a latched channel replaces it, recording or not.
  std::size_t addChannel(record::RecordingChannel channel,
                         std::optional<std::string> latched = std::nullopt);

  bool active() const { return active_.load(std::memory_order_relaxed); }
  // Any thread; a copy of the payload goes to the open recording, if any.
  void record(std::size_t channel, std::uint64_t log_time_ns, const std::string& payload);

  // A new recording for a flight (the control thread). Throws mcap::McapError naming the file
  // when it cannot be created (the caller tells and flies on unrecorded).
  void begin(int flight, const std::string& scenario, std::uint64_t started_at_ns,
             std::vector<mcap::Metadata> metadata, std::vector<mcap::Attachment> attachments);
  // Ends the open recording: `metadata` (the result) is added and it is closed in the background.
  void end(std::vector<mcap::Metadata> metadata);

  std::vector<RecordingInfo> list() const;  // newest last
  // The path of a listed recording's file name, none for any other name.
  std::optional<std::filesystem::path> find(const std::string& file) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  record::RecordingOptions options_;
  std::function<void(const std::string&)> notice_;
  std::vector<record::RecordingChannel> channels_;
  std::vector<std::optional<std::string>> latched_;  // (under mutex_)
  std::vector<bool> is_latched_;                     // fixed before the first flight
  mutable std::mutex mutex_;
  std::shared_ptr<record::Recording> current_;  // (under mutex_)
  std::size_t current_index_ = 0;               // its entry in list_
  std::vector<RecordingInfo> list_;
  std::vector<std::thread> closing_;
  std::atomic<bool> active_{false};
};

}  // namespace gpa::app
