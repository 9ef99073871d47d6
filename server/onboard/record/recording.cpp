#include "server/onboard/record/recording.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

namespace gpa::record {

namespace {

double steadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

constexpr double kDropNoticeInterval = 5.0;  // s between notices of drops

}  // namespace

std::string validate(const RecordingOptions& o) {
  if (std::string e = mcap::validate(o.writer); !e.empty()) return "writer." + e;
  if (o.queue_bytes < (1u << 16)) return "queue_bytes: at least 64 KiB";
  if (!std::isfinite(o.flush_interval_s) || o.flush_interval_s <= 0.0)
    return "flush_interval_s: must be positive";
  return {};
}

struct Recording::Item {
  enum class Kind { kMessage, kAttachment, kMetadata } kind = Kind::kMessage;
  std::uint64_t arrival = 0;
  std::size_t channel = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;
  std::string payload;
  mcap::Attachment attachment;
  mcap::Metadata metadata;
  std::size_t bytes() const { return payload.size() + attachment.data.size() + 64; }
};

Recording::Recording(const std::filesystem::path& path, const RecordingOptions& options,
                     std::vector<RecordingChannel> channels,
                     std::function<void(const std::string&)> on_notice)
    : options_(options), channels_(std::move(channels)), on_notice_(std::move(on_notice)) {
  if (std::string e = validate(options_); !e.empty())
    throw mcap::McapError("recording options: " + e);
  writer_ = std::make_unique<mcap::McapWriter>(path, options_.writer);
  for (const RecordingChannel& c : channels_) {
    const std::uint16_t schema = writer_->addSchema(c.schema_name, "jsonschema", c.schema);
    channel_ids_.push_back(writer_->addChannel(schema, c.topic, c.message_encoding, c.metadata));
    stats_.channels.push_back({c.topic, 0, 0});
  }
  offered_.assign(channels_.size(), 0);
  stats_.path = path;
  stats_.bytes = writer_->bytesWritten();
  thread_ = std::thread([this] { run(); });
}

Recording::~Recording() { close(); }

bool Recording::dropOne(Keep keep) {
  std::deque<Item>& q = queue_[static_cast<int>(keep)];
  if (q.empty()) return false;
  queued_bytes_ -= q.front().bytes();
  ++stats_.channels[q.front().channel].dropped;
  ++stats_.dropped;
  q.pop_front();
  return true;
}

void Recording::record(std::size_t channel, std::uint64_t log_time_ns, std::string payload) {
  const std::uint64_t now_ns =
      static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count());
  std::string notice;
  {
    std::unique_lock lock(mutex_);
    if (options_.wait_when_full)
      room_.wait(lock, [&] {
        return closing_ || failed_ || queued_bytes_ + payload.size() + 64 <= options_.queue_bytes ||
               queued_bytes_ == 0;
      });
    if (closing_ || channel >= channels_.size()) return;
    Item item;
    item.arrival = arrivals_++;
    item.channel = channel;
    item.sequence = offered_[channel]++;
    item.log_time = log_time_ns;
    item.publish_time = now_ns;
    item.payload = std::move(payload);
    const Keep keep = channels_[channel].keep;
    if (failed_) {
      ++stats_.channels[channel].dropped;
      ++stats_.dropped;
      return;
    }
    // Make room: the least important first, never a kAlways message.
    bool dropped = false;
    while (queued_bytes_ + item.bytes() > options_.queue_bytes) {
      if (dropOne(Keep::kDropFirst) || (keep != Keep::kDropFirst && dropOne(Keep::kDroppable))) {
        dropped = true;
        continue;
      }
      break;
    }
    if (queued_bytes_ + item.bytes() > options_.queue_bytes && keep != Keep::kAlways) {
      ++stats_.channels[channel].dropped;
      ++stats_.dropped;
      dropped = true;
    } else {
      queued_bytes_ += item.bytes();
      stats_.queue_peak_bytes = std::max(stats_.queue_peak_bytes, queued_bytes_);
      queue_[static_cast<int>(keep)].push_back(std::move(item));
    }
    if (dropped) {
      const double t = steadySeconds();
      if (t - last_drop_notice_ >= kDropNoticeInterval) {
        last_drop_notice_ = t;
        notice = "recording " + stats_.path.filename().string() +
                 ": the disk is not keeping up: " + std::to_string(stats_.dropped) +
                 " messages dropped so far (FPV frames first; state, inputs and events are kept)";
      }
    }
  }
  wake_.notify_one();
  if (!notice.empty() && on_notice_) on_notice_(notice);
}

void Recording::attach(mcap::Attachment attachment) {
  {
    std::lock_guard lock(mutex_);
    if (closing_ || failed_) return;
    Item item;
    item.kind = Item::Kind::kAttachment;
    item.arrival = arrivals_++;
    item.attachment = std::move(attachment);
    queued_bytes_ += item.bytes();
    queue_[static_cast<int>(Keep::kAlways)].push_back(std::move(item));
  }
  wake_.notify_one();
}

void Recording::addMetadata(mcap::Metadata metadata) {
  {
    std::lock_guard lock(mutex_);
    if (closing_ || failed_) return;
    Item item;
    item.kind = Item::Kind::kMetadata;
    item.arrival = arrivals_++;
    item.metadata = std::move(metadata);
    queued_bytes_ += item.bytes();
    queue_[static_cast<int>(Keep::kAlways)].push_back(std::move(item));
  }
  wake_.notify_one();
}

void Recording::write(Item& item) {
  switch (item.kind) {
    case Item::Kind::kMessage:
      writer_->write(channel_ids_[item.channel], item.sequence, item.log_time, item.publish_time,
                     item.payload);
      break;
    case Item::Kind::kAttachment:
      writer_->attach(item.attachment);
      break;
    case Item::Kind::kMetadata:
      writer_->addMetadata(item.metadata);
      break;
  }
}

void Recording::run() {
  double last_flush = steadySeconds();
  std::unique_lock lock(mutex_);
  while (true) {
    // The oldest item of all three queues: the file keeps the order of arrival.
    std::deque<Item>* next = nullptr;
    for (std::deque<Item>& q : queue_)
      if (!q.empty() && (!next || q.front().arrival < next->front().arrival)) next = &q;
    if (!next) {
      idle_.notify_all();
      if (closing_) break;
      wake_.wait_for(lock, std::chrono::duration<double>(options_.flush_interval_s));
      if (steadySeconds() - last_flush >= options_.flush_interval_s && !failed_) {
        lock.unlock();
        std::string error;
        try {
          writer_->flush();
        } catch (const mcap::McapError& e) {
          error = e.what();
        }
        lock.lock();
        last_flush = steadySeconds();
        if (!error.empty()) {
          failed_ = true;
          stats_.error = error;
        }
      }
      continue;
    }
    Item item = std::move(next->front());
    next->pop_front();
    queued_bytes_ -= item.bytes();
    room_.notify_all();
    if (failed_) continue;
    writing_ = true;
    lock.unlock();
    std::string error;
    try {
      write(item);
      if (steadySeconds() - last_flush >= options_.flush_interval_s) {
        writer_->flush();
        last_flush = steadySeconds();
      }
    } catch (const mcap::McapError& e) {
      error = e.what();
    }
    lock.lock();
    writing_ = false;
    if (item.kind == Item::Kind::kMessage) {
      if (error.empty()) {
        ++stats_.channels[item.channel].written;
        ++stats_.messages;
      } else {
        ++stats_.channels[item.channel].dropped;
        ++stats_.dropped;
      }
    }
    stats_.bytes = writer_->bytesWritten();
    if (!error.empty()) {
      failed_ = true;
      stats_.error = error;
      lock.unlock();
      if (on_notice_) on_notice_("recording " + stats_.path.filename().string() + ": " + error);
      lock.lock();
    }
  }
}

void Recording::drain() {
  std::unique_lock lock(mutex_);
  wake_.notify_one();
  idle_.wait(lock, [&] {
    return !writing_ && std::all_of(std::begin(queue_), std::end(queue_),
                                    [](const std::deque<Item>& q) { return q.empty(); });
  });
}

RecordingStats Recording::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

RecordingStats Recording::close() {
  {
    std::lock_guard lock(mutex_);
    if (!closing_) closing_ = true;
  }
  room_.notify_all();
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  std::lock_guard lock(mutex_);
  if (!stats_.closed && writer_) {
    try {
      writer_->close();
      stats_.closed = true;
    } catch (const mcap::McapError& e) {
      if (stats_.error.empty()) stats_.error = e.what();
    }
    stats_.bytes = writer_->bytesWritten();
  }
  return stats_;
}

}  // namespace gpa::record
