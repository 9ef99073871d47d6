#include "server/onboard/replay/player.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace gpa::replay {

namespace {

constexpr std::size_t kCachedChunks = 8;
constexpr auto kStatusInterval = std::chrono::milliseconds(250);
constexpr auto kLongestSleep = std::chrono::milliseconds(20);

bool flag(const mcap::Channel& c, const char* key) {
  const auto it = c.metadata.find(key);
  return it != c.metadata.end() && it->second == "true";
}

}  // namespace

Player::Player(const std::filesystem::path& file) : file_(file) {
  reader_ = std::make_unique<mcap::McapReader>(file);  // throws naming the file
  mcap::ScanVisitor visitor;
  visitor.metadata = [&](const mcap::Metadata& m) { metadata_.push_back(m); };
  const mcap::ScanResult scan = reader_->scan(visitor);
  if (scan.fault) note_ = "the recording ends early: " + mcap::describe(*scan.fault);
  chunks_ = scan.chunks;
  std::map<std::uint16_t, std::uint16_t> index_of;  // channel id -> channels_ index
  for (const auto& [id, c] : scan.channels) {
    PlayerChannel pc;
    pc.channel = c;
    if (const auto s = scan.schemas.find(c.schema_id); s != scan.schemas.end())
      pc.schema = s->second;
    pc.latched = flag(c, "latched");
    pc.every_message = flag(c, "every_message");
    index_of[id] = static_cast<std::uint16_t>(channels_.size());
    channels_.push_back(std::move(pc));
  }
  for (std::uint32_t k = 0; k < chunks_.size(); ++k) {
    std::uint32_t i = 0;
    const auto fault = reader_->readChunk(chunks_[k], [&](const mcap::Message& m) {
      entries_.push_back({m.log_time, k, i++, index_of.at(m.channel_id)});
    });
    if (fault) throw mcap::McapError(file.string() + ": " + mcap::describe(*fault));
  }
  if (entries_.empty())
    throw mcap::McapError(file.string() + ": no message to play" +
                          (note_.empty() ? "" : " (" + note_ + ")"));
  std::stable_sort(entries_.begin(), entries_.end(),
                   [](const Entry& a, const Entry& b) { return a.log_time < b.log_time; });
  by_channel_.resize(channels_.size());
  for (std::uint32_t i = 0; i < entries_.size(); ++i) by_channel_[entries_[i].channel].push_back(i);
  anchor_ns_ = entries_.front().log_time;
}

Player::~Player() { stop(); }

std::string Player::payload(const Entry& e) {
  std::shared_ptr<std::vector<mcap::Message>> chunk;
  {
    std::lock_guard lock(cache_mutex_);
    if (const auto it = cache_.find(e.chunk); it != cache_.end()) {
      chunk = it->second;
      std::erase(cache_order_, e.chunk);
      cache_order_.push_back(e.chunk);
    }
  }
  if (!chunk) {
    chunk = std::make_shared<std::vector<mcap::Message>>();
    // (Checked by the constructor already: a fault here means the file changed under us.)
    const auto fault =
        reader_->readChunk(chunks_[e.chunk], [&](const mcap::Message& m) { chunk->push_back(m); });
    if (fault) throw mcap::McapError(file_.string() + ": " + mcap::describe(*fault));
    std::lock_guard lock(cache_mutex_);
    cache_[e.chunk] = chunk;
    cache_order_.push_back(e.chunk);
    while (cache_order_.size() > kCachedChunks) {
      cache_.erase(cache_order_.front());
      cache_order_.erase(cache_order_.begin());
    }
  }
  return chunk->at(e.index).data;  // a copy: the cache may drop the chunk
}

void Player::start(Sink sink, std::function<void(const PlayerStatus&)> on_change) {
  {
    std::lock_guard lock(mutex_);
    sink_ = std::move(sink);
    on_change_ = std::move(on_change);
  }
  handOverStateAt(entries_.front().log_time);
  thread_ = std::thread([this] { run(); });
  changed();
}

void Player::stop() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

std::uint64_t Player::positionNow() const {
  if (!playing_) return anchor_ns_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - anchor_wall_).count();
  const double p = static_cast<double>(anchor_ns_) + elapsed * speed_ * 1e9;
  return std::min(static_cast<std::uint64_t>(p), entries_.back().log_time);
}

void Player::play() {
  {
    std::lock_guard lock(mutex_);
    if (playing_) return;
    if (ended_) {
      anchor_ns_ = entries_.front().log_time;
      cursor_ = 0;
      ended_ = false;
    }
    playing_ = true;
    anchor_wall_ = std::chrono::steady_clock::now();
  }
  wake_.notify_all();
  changed();
}

void Player::pause() {
  {
    std::lock_guard lock(mutex_);
    if (!playing_) return;
    anchor_ns_ = positionNow();
    playing_ = false;
  }
  wake_.notify_all();
  changed();
}

std::string Player::seek(std::uint64_t position_ns) {
  const std::uint64_t start = entries_.front().log_time, end = entries_.back().log_time;
  if (position_ns < start || position_ns > end)
    return "position " + std::to_string(position_ns) + " ns lies outside the recording (" +
           std::to_string(start) + " .. " + std::to_string(end) + ")";
  {
    std::lock_guard lock(mutex_);
    anchor_ns_ = position_ns;
    anchor_wall_ = std::chrono::steady_clock::now();
    cursor_ = static_cast<std::size_t>(
        std::upper_bound(entries_.begin(), entries_.end(), position_ns,
                         [](std::uint64_t t, const Entry& e) { return t < e.log_time; }) -
        entries_.begin());
    ended_ = false;
    ++generation_;
    handover_ = position_ns;  // by the playback thread: chunk reads stay off the caller's
  }
  wake_.notify_all();
  changed();
  return {};
}

std::string Player::setSpeed(double speed) {
  if (!std::isfinite(speed) || speed < 0.25 || speed > 4.0)
    return "speed must lie in 0.25 .. 4 (got " + std::to_string(speed) + ")";
  {
    std::lock_guard lock(mutex_);
    anchor_ns_ = positionNow();
    anchor_wall_ = std::chrono::steady_clock::now();
    speed_ = speed;
  }
  wake_.notify_all();
  changed();
  return {};
}

PlayerStatus Player::status() const {
  std::lock_guard lock(mutex_);
  PlayerStatus s;
  s.playing = playing_;
  s.ended = ended_;
  s.speed = speed_;
  s.start_ns = entries_.front().log_time;
  s.end_ns = entries_.back().log_time;
  s.position_ns = positionNow();
  s.messages = entries_.size();
  s.played = played_;
  return s;
}

void Player::changed() {
  std::function<void(const PlayerStatus&)> f;
  {
    std::lock_guard lock(mutex_);
    f = on_change_;
  }
  if (f) f(status());
}

void Player::handOverStateAt(std::uint64_t position_ns) {
  Sink sink;
  {
    std::lock_guard lock(mutex_);
    sink = sink_;
  }
  if (!sink) return;
  std::vector<std::uint32_t> newest;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    if (channels_[c].every_message) continue;
    const std::vector<std::uint32_t>& at = by_channel_[c];
    const auto it = std::upper_bound(
        at.begin(), at.end(), position_ns,
        [&](std::uint64_t t, std::uint32_t i) { return t < entries_[i].log_time; });
    if (it != at.begin()) newest.push_back(*(it - 1));
  }
  std::sort(newest.begin(), newest.end());  // in log-time order
  for (std::uint32_t i : newest)
    sink(entries_[i].channel, entries_[i].log_time, payload(entries_[i]));
}

void Player::run() {
  auto last_status = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  while (!quit_) {
    if (handover_) {  // a seek: the flight as it stood there, before anything else plays
      const std::uint64_t at = *handover_;
      handover_.reset();
      lock.unlock();
      handOverStateAt(at);
      lock.lock();
      continue;
    }
    if (!playing_) {
      wake_.wait(lock, [&] { return quit_ || playing_ || handover_; });
      continue;
    }
    const std::uint64_t target = positionNow();
    const std::uint64_t generation = generation_;
    while (cursor_ < entries_.size() && entries_[cursor_].log_time <= target &&
           generation == generation_ && playing_ && !quit_) {
      const Entry e = entries_[cursor_++];
      ++played_;
      const Sink sink = sink_;
      lock.unlock();
      sink(e.channel, e.log_time, payload(e));
      lock.lock();
    }
    if (generation != generation_) continue;
    const auto now = std::chrono::steady_clock::now();
    if (cursor_ >= entries_.size()) {  // the end: paused there
      anchor_ns_ = entries_.back().log_time;
      playing_ = false;
      ended_ = true;
      lock.unlock();
      changed();
      lock.lock();
      continue;
    }
    if (now - last_status >= kStatusInterval) {
      last_status = now;
      lock.unlock();
      changed();
      lock.lock();
      continue;
    }
    // Until the next message is due (at most kLongestSleep: the controls are heard at once).
    const double wait_s = static_cast<double>(entries_[cursor_].log_time - target) / 1e9 / speed_;
    const auto wait = std::min<std::chrono::steady_clock::duration>(
        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(wait_s)),
        kLongestSleep);
    wake_.wait_for(lock, wait);
  }
}

}  // namespace gpa::replay
