#include "server/files/mcap/mcap_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "server/files/mcap/mcap_bytes.hpp"

namespace gpa::mcap {

using namespace bytes;

std::string validate(const WriterOptions& o) {
  if (o.chunk_size == 0) return "chunk_size: must be positive";
  if (o.zstd_level < 1 || o.zstd_level > 19) return "zstd_level: must be 1..19";
  return {};
}

McapWriter::McapWriter(const std::filesystem::path& path, WriterOptions options)
    : path_(path), options_(std::move(options)) {
  if (const std::string e = validate(options_); !e.empty())
    throw McapError("mcap writer options: " + e);
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw McapError(path.string() + ": cannot create: " + std::string(std::strerror(errno)));
  std::string head(kMagic.begin(), kMagic.end());
  std::string content;
  putString(content, options_.profile);
  putString(content, options_.library);
  putRecordHead(head, Opcode::kHeader, content.size());
  head += content;
  writeOut(head);
}

McapWriter::~McapWriter() {
  if (fd_ < 0) return;
  try {
    close();
  } catch (const McapError&) {
    ::close(fd_);
  }
}

void McapWriter::writeOut(std::string_view b) {
  data_crc_ = crc32(b, data_crc_);
  std::size_t done = 0;
  while (done < b.size()) {
    const ssize_t n = ::write(fd_, b.data() + done, b.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw McapError(path_.string() + ": write failed: " + std::string(std::strerror(errno)));
    }
    done += static_cast<std::size_t>(n);
  }
  offset_ += b.size();
}

std::uint16_t McapWriter::addSchema(const std::string& name, const std::string& encoding,
                                    const std::string& data) {
  if (closed()) throw McapError(path_.string() + ": addSchema after close");
  if (schemas_.size() >= 0xFFFF) throw McapError(path_.string() + ": too many schemas");
  Schema s;
  s.id = static_cast<std::uint16_t>(schemas_.size() + 1);
  s.name = name;
  s.encoding = encoding;
  s.data = data;
  schemas_.push_back(std::move(s));
  schema_written_.push_back(false);
  stats_.schema_count = static_cast<std::uint16_t>(schemas_.size());
  return schemas_.back().id;
}

std::uint16_t McapWriter::addChannel(std::uint16_t schema_id, const std::string& topic,
                                     const std::string& message_encoding,
                                     const StringMap& metadata) {
  if (closed()) throw McapError(path_.string() + ": addChannel after close");
  if (schema_id > schemas_.size())
    throw McapError(path_.string() + ": channel " + topic + ": no schema " +
                    std::to_string(schema_id));
  if (channels_.size() >= 0xFFFF) throw McapError(path_.string() + ": too many channels");
  Channel c;
  c.id = static_cast<std::uint16_t>(channels_.size() + 1);
  c.schema_id = schema_id;
  c.topic = topic;
  c.message_encoding = message_encoding;
  c.metadata = metadata;
  channels_.push_back(std::move(c));
  channel_written_.push_back(false);
  stats_.channel_count = static_cast<std::uint32_t>(channels_.size());
  stats_.channel_message_counts[channels_.back().id] = 0;
  return channels_.back().id;
}

namespace {

void putSchema(std::string& out, const Schema& s) {
  std::string c;
  putU16(c, s.id);
  putString(c, s.name);
  putString(c, s.encoding);
  putString(c, s.data);
  putRecordHead(out, Opcode::kSchema, c.size());
  out += c;
}

void putChannel(std::string& out, const Channel& ch) {
  std::string c;
  putU16(c, ch.id);
  putU16(c, ch.schema_id);
  putString(c, ch.topic);
  putString(c, ch.message_encoding);
  putMap(c, ch.metadata);
  putRecordHead(out, Opcode::kChannel, c.size());
  out += c;
}

}  // namespace

void McapWriter::ensureDefined(std::uint16_t channel_id) {
  const Channel& ch = channels_[channel_id - 1];
  if (ch.schema_id != 0 && !schema_written_[ch.schema_id - 1]) {
    putSchema(chunk_, schemas_[ch.schema_id - 1]);
    schema_written_[ch.schema_id - 1] = true;
  }
  if (!channel_written_[channel_id - 1]) {
    putChannel(chunk_, ch);
    channel_written_[channel_id - 1] = true;
  }
}

void McapWriter::write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                       std::uint64_t publish_time, std::string_view data) {
  if (closed()) throw McapError(path_.string() + ": write after close");
  if (channel_id == 0 || channel_id > channels_.size())
    throw McapError(path_.string() + ": write: no channel " + std::to_string(channel_id));
  ensureDefined(channel_id);
  chunk_index_[channel_id].emplace_back(log_time, chunk_.size());
  putRecordHead(chunk_, Opcode::kMessage, 2 + 4 + 8 + 8 + data.size());
  putU16(chunk_, channel_id);
  putU32(chunk_, sequence);
  putU64(chunk_, log_time);
  putU64(chunk_, publish_time);
  chunk_.append(data);
  if (!chunk_has_messages_ || log_time < chunk_start_) chunk_start_ = log_time;
  if (!chunk_has_messages_ || log_time > chunk_end_) chunk_end_ = log_time;
  chunk_has_messages_ = true;
  if (stats_.message_count == 0 || log_time < stats_.message_start_time)
    stats_.message_start_time = log_time;
  if (stats_.message_count == 0 || log_time > stats_.message_end_time)
    stats_.message_end_time = log_time;
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_size) closeChunk();
}

void McapWriter::closeChunk() {
  if (chunk_.empty()) return;
  compress(options_.compression, chunk_, compressed_, options_.zstd_level);
  const std::string compression = compressionName(options_.compression);

  ChunkIndex index;
  index.message_start_time = chunk_has_messages_ ? chunk_start_ : 0;
  index.message_end_time = chunk_has_messages_ ? chunk_end_ : 0;
  index.chunk_start_offset = offset_;
  index.compression = compression;
  index.compressed_size = compressed_.size();
  index.uncompressed_size = chunk_.size();

  out_.clear();
  const std::uint64_t content = 8 + 8 + 8 + 4 + 4 + compression.size() + 8 + compressed_.size();
  putRecordHead(out_, Opcode::kChunk, content);
  putU64(out_, index.message_start_time);
  putU64(out_, index.message_end_time);
  putU64(out_, chunk_.size());
  putU32(out_, crc32(chunk_));
  putString(out_, compression);
  putU64(out_, compressed_.size());
  out_ += compressed_;
  index.chunk_length = out_.size();

  for (auto& [channel, entries] : chunk_index_) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    index.message_index_offsets[channel] = offset_ + out_.size();
    putRecordHead(out_, Opcode::kMessageIndex, 2 + 4 + 16 * entries.size());
    putU16(out_, channel);
    putU32(out_, static_cast<std::uint32_t>(16 * entries.size()));
    for (const auto& [t, at] : entries) {
      putU64(out_, t);
      putU64(out_, at);
    }
  }
  index.message_index_length = out_.size() - index.chunk_length;
  writeOut(out_);
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::flush() {
  if (closed()) throw McapError(path_.string() + ": flush after close");
  closeChunk();
}

void McapWriter::attach(const Attachment& a) {
  if (closed()) throw McapError(path_.string() + ": attach after close");
  std::string c;
  putU64(c, a.log_time);
  putU64(c, a.create_time);
  putString(c, a.name);
  putString(c, a.media_type);
  putU64(c, a.data.size());
  c += a.data;
  putU32(c, crc32(c));
  out_.clear();
  putRecordHead(out_, Opcode::kAttachment, c.size());
  AttachmentIndex index;
  index.offset = offset_;
  index.length = out_.size() + c.size();
  index.log_time = a.log_time;
  index.create_time = a.create_time;
  index.data_size = a.data.size();
  index.name = a.name;
  index.media_type = a.media_type;
  writeOut(out_);
  writeOut(c);
  attachment_indexes_.push_back(std::move(index));
  ++stats_.attachment_count;
}

void McapWriter::addMetadata(const Metadata& m) {
  if (closed()) throw McapError(path_.string() + ": addMetadata after close");
  std::string c;
  putString(c, m.name);
  putMap(c, m.metadata);
  out_.clear();
  putRecordHead(out_, Opcode::kMetadata, c.size());
  out_ += c;
  metadata_indexes_.push_back({offset_, out_.size(), m.name});
  writeOut(out_);
  ++stats_.metadata_count;
}

void McapWriter::close() {
  if (closed()) return;
  closeChunk();
  // Schemas and channels no message used: in the data section too, so that a streaming reader
  // learns of them.
  std::string unused;
  for (const Schema& s : schemas_)
    if (!schema_written_[s.id - 1]) putSchema(unused, s);
  for (const Channel& c : channels_)
    if (!channel_written_[c.id - 1]) putChannel(unused, c);
  if (!unused.empty()) writeOut(unused);
  std::string tail;
  putRecordHead(tail, Opcode::kDataEnd, 4);
  putU32(tail, data_crc_);
  const std::uint64_t summary_start = offset_ + tail.size();

  // The summary: each group's records, and where each group starts.
  std::string summary;
  struct Group {
    Opcode op;
    std::uint64_t start, length;
  };
  std::vector<Group> groups;
  auto group = [&](Opcode op, auto&& put) {
    const std::size_t before = summary.size();
    put();
    if (summary.size() > before)
      groups.push_back({op, summary_start + before, summary.size() - before});
  };
  group(Opcode::kSchema, [&] {
    for (const Schema& s : schemas_) putSchema(summary, s);
  });
  group(Opcode::kChannel, [&] {
    for (const Channel& c : channels_) putChannel(summary, c);
  });
  group(Opcode::kStatistics, [&] {
    std::string c;
    putU64(c, stats_.message_count);
    putU16(c, stats_.schema_count);
    putU32(c, stats_.channel_count);
    putU32(c, stats_.attachment_count);
    putU32(c, stats_.metadata_count);
    putU32(c, stats_.chunk_count);
    putU64(c, stats_.message_start_time);
    putU64(c, stats_.message_end_time);
    putU32(c, static_cast<std::uint32_t>(10 * stats_.channel_message_counts.size()));
    for (const auto& [id, n] : stats_.channel_message_counts) {
      putU16(c, id);
      putU64(c, n);
    }
    putRecordHead(summary, Opcode::kStatistics, c.size());
    summary += c;
  });
  group(Opcode::kChunkIndex, [&] {
    for (const ChunkIndex& i : chunk_indexes_) {
      std::string c;
      putU64(c, i.message_start_time);
      putU64(c, i.message_end_time);
      putU64(c, i.chunk_start_offset);
      putU64(c, i.chunk_length);
      putU32(c, static_cast<std::uint32_t>(10 * i.message_index_offsets.size()));
      for (const auto& [id, at] : i.message_index_offsets) {
        putU16(c, id);
        putU64(c, at);
      }
      putU64(c, i.message_index_length);
      putString(c, i.compression);
      putU64(c, i.compressed_size);
      putU64(c, i.uncompressed_size);
      putRecordHead(summary, Opcode::kChunkIndex, c.size());
      summary += c;
    }
  });
  group(Opcode::kAttachmentIndex, [&] {
    for (const AttachmentIndex& i : attachment_indexes_) {
      std::string c;
      putU64(c, i.offset);
      putU64(c, i.length);
      putU64(c, i.log_time);
      putU64(c, i.create_time);
      putU64(c, i.data_size);
      putString(c, i.name);
      putString(c, i.media_type);
      putRecordHead(summary, Opcode::kAttachmentIndex, c.size());
      summary += c;
    }
  });
  group(Opcode::kMetadataIndex, [&] {
    for (const MetadataIndex& i : metadata_indexes_) {
      std::string c;
      putU64(c, i.offset);
      putU64(c, i.length);
      putString(c, i.name);
      putRecordHead(summary, Opcode::kMetadataIndex, c.size());
      summary += c;
    }
  });
  const std::uint64_t summary_offset_start = summary_start + summary.size();
  for (const Group& g : groups) {
    putRecordHead(summary, Opcode::kSummaryOffset, 1 + 8 + 8);
    putU8(summary, static_cast<std::uint8_t>(g.op));
    putU64(summary, g.start);
    putU64(summary, g.length);
  }
  std::string footer;
  putRecordHead(footer, Opcode::kFooter, 8 + 8 + 4);
  putU64(footer, summary_start);
  putU64(footer, summary_offset_start);
  // The summary CRC covers the summary and summary offset sections and the footer up to itself.
  putU32(footer, crc32(footer, crc32(summary)));
  footer.append(kMagic.begin(), kMagic.end());
  writeOut(tail + summary + footer);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0)
    throw McapError(path_.string() + ": close failed: " + std::string(std::strerror(errno)));
}

}  // namespace gpa::mcap
