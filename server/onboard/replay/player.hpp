// A recorded flight played back (gpa-server --replay): the messages of an MCAP recording
// (server/files/mcap) handed to a sink in log-time order, paced to the wall clock at a speed of
// 0.25-4x, with play, pause and seek.
//
// The constructor checks the whole file (McapReader::scan) and keeps an index of every message
// (its log time, chunk and place in the chunk); payloads are read chunk by chunk as playback
// reaches them (a few decompressed chunks are kept). A file cut short (a server killed
// mid-flight) plays to its last complete chunk, and note() says where it ends.
//
// After a seek (and at the start), each channel's newest message at or before the new position is
// handed over at once, so a console shows the flight as it stood there; channels whose messages
// are each one of a kind (events, replan statistics: the recording's channel metadata
// "every_message") are not repeated. One thread of its own paces the playback and reads the
// chunks (a seek's hand-over too, before anything else plays); the controls and status() may be
// called from any thread and return at once.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "server/files/mcap/mcap_reader.hpp"
#include "server/files/mcap/mcap_records.hpp"

namespace gpa::replay {

struct PlayerChannel {
  mcap::Channel channel;
  mcap::Schema schema;         // id 0: schemaless
  bool latched = false;        // the recording's channel metadata "latched": "true"
  bool every_message = false;  // ... "every_message": "true"
};

struct PlayerStatus {
  bool playing = false;
  bool ended = false;  // played to the end (paused there)
  double speed = 1.0;
  std::uint64_t start_ns = 0, end_ns = 0;  // the first and last message's log time
  std::uint64_t position_ns = 0;
  std::uint64_t messages = 0, played = 0;  // in the file; handed over since the start
};

class Player {
 public:
  // Called with the index of a channel in channels(), the message's log time and its data.
  using Sink = std::function<void(std::size_t channel, std::uint64_t log_time_ns,
                                  const std::string& payload)>;

  // Throws mcap::McapError naming the file when it is not an MCAP recording or holds no message.
  explicit Player(const std::filesystem::path& file);
  ~Player();  // stop()
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  const std::vector<PlayerChannel>& channels() const { return channels_; }
  const std::vector<mcap::Metadata>& metadata() const { return metadata_; }
  const std::string& note() const { return note_; }  // "" for a whole file, else where it ends
  const std::filesystem::path& file() const { return file_; }

  // Starts the playback thread, paused at the start (the flight as it stood there is handed over
  // first). on_change: told after every control and about 4 times a second while playing.
  void start(Sink sink, std::function<void(const PlayerStatus&)> on_change = {});
  void stop();

  void play();  // from the end: from the start again
  void pause();
  // position_ns: a log time within [start_ns, end_ns]; "" or why not.
  std::string seek(std::uint64_t position_ns);
  std::string setSpeed(double speed);  // 0.25 .. 4
  PlayerStatus status() const;

 private:
  struct Entry {
    std::uint64_t log_time;
    std::uint32_t chunk, index;  // the message's chunk and its place in the chunk
    std::uint16_t channel;       // index into channels_
  };
  std::string payload(const Entry& e);  // reads (and caches) its chunk
  void run();
  void handOverStateAt(std::uint64_t position_ns);  // each channel's newest at or before
  std::uint64_t positionNow() const;                // (under mutex_)
  void changed();

  std::filesystem::path file_;
  std::unique_ptr<mcap::McapReader> reader_;
  std::vector<mcap::ChunkIndex> chunks_;
  std::vector<PlayerChannel> channels_;
  std::vector<mcap::Metadata> metadata_;
  std::string note_;
  std::vector<Entry> entries_;                          // by log time
  std::vector<std::vector<std::uint32_t>> by_channel_;  // entries_ positions, per channel

  std::mutex cache_mutex_;
  std::map<std::uint32_t, std::shared_ptr<std::vector<mcap::Message>>> cache_;
  std::vector<std::uint32_t> cache_order_;  // least recently used first

  mutable std::mutex mutex_;
  std::condition_variable wake_;
  Sink sink_;
  std::function<void(const PlayerStatus&)> on_change_;
  bool playing_ = false, ended_ = false, quit_ = false;
  double speed_ = 1.0;
  std::size_t cursor_ = 0;       // the next entry to hand over
  std::uint64_t anchor_ns_ = 0;  // the position at anchor_wall_
  std::chrono::steady_clock::time_point anchor_wall_;
  std::uint64_t played_ = 0;
  std::uint64_t generation_ = 0;           // counts seeks
  std::optional<std::uint64_t> handover_;  // a seek's position, to hand the state over at
  std::thread thread_;
};

}  // namespace gpa::replay
