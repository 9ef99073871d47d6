#include "server/files/mcap/mcap_reader.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <tuple>

#include "server/files/mcap/mcap_bytes.hpp"

namespace gpa::mcap {

using bytes::Cursor;
using bytes::DecodeFault;

std::string describe(const ReadFault& f) {
  return "byte " + std::to_string(f.offset) + ": " + f.what;
}

McapReader::McapReader(const std::filesystem::path& path, ReaderOptions options)
    : path_(path), options_(options) {
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) throw McapError(path.string() + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd_);
    throw McapError(path.string() + ": not a regular file");
  }
  size_ = static_cast<std::uint64_t>(st.st_size);
}

McapReader::~McapReader() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {

constexpr std::uint64_t kRecordHead = 9;  // opcode u8 + length u64

bool isMagic(const std::string& b) {
  return b.size() == kMagic.size() &&
         std::equal(kMagic.begin(), kMagic.end(), b.begin(),
                    [](std::uint8_t m, char c) { return m == static_cast<std::uint8_t>(c); });
}

[[noreturn]] void fault(std::uint64_t offset, const std::string& what) {
  throw DecodeFault{offset, what};
}

// Reads n bytes at `offset` (the caller has checked they are in the file).
void readAt(int fd, std::uint64_t offset, std::uint64_t n, std::string& out) {
  out.resize(n);
  std::uint64_t done = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, out.data() + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0)
      fault(offset + done,
            std::string("read failed: ") + (r < 0 ? std::strerror(errno) : "end of file"));
    done += static_cast<std::uint64_t>(r);
  }
}

Schema parseSchema(Cursor& c) {
  Schema s;
  s.id = c.u16("Schema.id");
  s.name = c.string("Schema.name");
  s.encoding = c.string("Schema.encoding");
  const std::uint32_t n = c.u32("Schema.data");
  s.data = std::string(c.bytes(n, "Schema.data"));
  if (s.id == 0) c.fail("Schema: id 0 is reserved");
  return s;
}

Channel parseChannel(Cursor& c) {
  Channel ch;
  ch.id = c.u16("Channel.id");
  ch.schema_id = c.u16("Channel.schema_id");
  ch.topic = c.string("Channel.topic");
  ch.message_encoding = c.string("Channel.message_encoding");
  ch.metadata = c.stringMap("Channel.metadata");
  return ch;
}

Message parseMessage(Cursor& c) {
  Message m;
  m.channel_id = c.u16("Message.channel_id");
  m.sequence = c.u32("Message.sequence");
  m.log_time = c.u64("Message.log_time");
  m.publish_time = c.u64("Message.publish_time");
  m.data = std::string(c.rest());
  return m;
}

bool sameSchema(const Schema& a, const Schema& b) {
  return std::tie(a.id, a.name, a.encoding, a.data) == std::tie(b.id, b.name, b.encoding, b.data);
}
bool sameChannel(const Channel& a, const Channel& b) {
  return std::tie(a.id, a.schema_id, a.topic, a.message_encoding, a.metadata) ==
         std::tie(b.id, b.schema_id, b.topic, b.message_encoding, b.metadata);
}

// Definitions seen so far (a redefinition must be identical).
struct Definitions {
  std::map<std::uint16_t, Schema>& schemas;
  std::map<std::uint16_t, Channel>& channels;
  void add(const Schema& s, const Cursor& at) {
    const auto [it, fresh] = schemas.emplace(s.id, s);
    if (!fresh && !sameSchema(it->second, s))
      at.fail("Schema " + std::to_string(s.id) + " redefined differently");
  }
  void add(const Channel& ch, const Cursor& at) {
    if (ch.schema_id != 0 && !schemas.count(ch.schema_id))
      at.fail("Channel " + std::to_string(ch.id) + " (" + ch.topic + "): schema " +
              std::to_string(ch.schema_id) + " not defined before it");
    const auto [it, fresh] = channels.emplace(ch.id, ch);
    if (!fresh && !sameChannel(it->second, ch))
      at.fail("Channel " + std::to_string(ch.id) + " redefined differently");
  }
};

struct ChunkMessage {
  std::uint16_t channel;
  std::uint64_t log_time, offset;  // offset in the uncompressed records
};

// Checks one Chunk record's content (at file offset `at`, after its head) and hands over its
// messages; definitions found inside go to `defs` (null: they must already be there).
void readChunkContent(std::string_view content, std::uint64_t at, const ReaderOptions& options,
                      std::string& records, Definitions* defs,
                      const std::map<std::uint16_t, Channel>& channels, const ScanVisitor* visitor,
                      const std::function<void(const Message&)>& on_message, ChunkIndex& index,
                      std::vector<ChunkMessage>& messages) {
  Cursor c(content, at);
  index.message_start_time = c.u64("Chunk.message_start_time");
  index.message_end_time = c.u64("Chunk.message_end_time");
  index.uncompressed_size = c.u64("Chunk.uncompressed_size");
  const std::uint32_t crc = c.u32("Chunk.uncompressed_crc");
  index.compression = c.string("Chunk.compression");
  Compression compression{};
  if (!parseCompression(index.compression, compression))
    c.fail("Chunk: unknown compression '" + index.compression + "'");
  const std::uint64_t n = c.u64("Chunk.records");
  const std::uint64_t records_at = c.offset();
  const std::string_view compressed = c.bytes(n, "Chunk.records");
  if (c.left() != 0) c.fail("Chunk: " + std::to_string(c.left()) + " bytes after its records");
  index.compressed_size = n;
  if (index.uncompressed_size > options.max_chunk_bytes)
    fault(at, "Chunk: uncompressed_size " + std::to_string(index.uncompressed_size) +
                  " exceeds the reader's limit of " + std::to_string(options.max_chunk_bytes));
  if (const std::string e =
          bytes::decompress(compression, compressed, index.uncompressed_size, records);
      !e.empty())
    fault(records_at, "Chunk: " + e);
  if (crc != 0 && bytes::crc32(records) != crc)
    fault(at, "Chunk: the CRC of its records is " + std::to_string(bytes::crc32(records)) +
                  ", the chunk says " + std::to_string(crc));

  std::vector<Message> pending;
  std::size_t pos = 0;
  auto inner = [&](const std::string& what) {
    fault(at, "Chunk: its record at uncompressed offset " + std::to_string(pos) + ": " + what);
  };
  while (pos < records.size()) {
    if (records.size() - pos < kRecordHead) inner("ends inside a record head");
    Cursor head(std::string_view(records).substr(pos, kRecordHead), 0);
    const std::uint8_t op = head.u8("opcode");
    const std::uint64_t len = head.u64("length");
    if (len > records.size() - pos - kRecordHead)
      inner(std::string(opcodeName(op)) + " of " + std::to_string(len) +
            " bytes overruns the chunk");
    Cursor body(std::string_view(records).substr(pos + kRecordHead, len), 0);
    try {
      switch (static_cast<Opcode>(op)) {
        case Opcode::kSchema: {
          const Schema s = parseSchema(body);
          if (!defs) break;
          defs->add(s, body);
          if (visitor && visitor->schema) visitor->schema(s);
          break;
        }
        case Opcode::kChannel: {
          const Channel ch = parseChannel(body);
          if (!defs) break;
          defs->add(ch, body);
          if (visitor && visitor->channel) visitor->channel(ch);
          break;
        }
        case Opcode::kMessage: {
          Message m = parseMessage(body);
          if (!channels.count(m.channel_id))
            body.fail("Message on channel " + std::to_string(m.channel_id) +
                      ", which is not defined before it");
          if (m.log_time < index.message_start_time || m.log_time > index.message_end_time)
            body.fail("Message log_time " + std::to_string(m.log_time) +
                      " outside the chunk's range");
          messages.push_back({m.channel_id, m.log_time, pos});
          pending.push_back(std::move(m));
          break;
        }
        default:
          body.fail(std::string("a ") + opcodeName(op) + " record (opcode " + std::to_string(op) +
                    ") has no place in a chunk");
      }
    } catch (const DecodeFault& f) {
      inner(f.what + (f.offset ? " (at its byte " + std::to_string(f.offset) + ")" : ""));
    }
    pos += kRecordHead + len;
  }
  for (const Message& m : pending) on_message(m);
}

// Checks a Message Index against the messages of the chunk before it.
void checkMessageIndex(Cursor& c, const std::vector<ChunkMessage>& messages,
                       std::map<std::uint16_t, std::uint64_t>& offsets, std::uint64_t at) {
  const std::uint16_t channel = c.u16("Message Index.channel_id");
  const std::uint32_t n = c.u32("Message Index.records");
  const std::uint64_t entries_at = c.offset();
  Cursor entries(c.bytes(n, "Message Index.records"), entries_at);
  if (n % 16 != 0) c.fail("Message Index: records of " + std::to_string(n) + " bytes, not 16 each");
  std::vector<std::pair<std::uint64_t, std::uint64_t>> listed, actual;  // (offset, time)
  while (entries.left() > 0) {
    const std::uint64_t t = entries.u64("Message Index.timestamp");
    listed.emplace_back(entries.u64("Message Index.offset"), t);
  }
  for (const ChunkMessage& m : messages)
    if (m.channel == channel) actual.emplace_back(m.offset, m.log_time);
  std::sort(listed.begin(), listed.end());
  if (listed != actual)
    c.fail("Message Index of channel " + std::to_string(channel) + " lists " +
           std::to_string(listed.size()) + " messages that do not match the chunk's " +
           std::to_string(actual.size()));
  if (!offsets.emplace(channel, at).second)
    c.fail("a second Message Index of channel " + std::to_string(channel) + " for one chunk");
}

bool sameChunkIndex(const ChunkIndex& a, const ChunkIndex& b) {
  return std::tie(a.message_start_time, a.message_end_time, a.chunk_start_offset, a.chunk_length,
                  a.message_index_offsets, a.message_index_length, a.compression, a.compressed_size,
                  a.uncompressed_size) ==
         std::tie(b.message_start_time, b.message_end_time, b.chunk_start_offset, b.chunk_length,
                  b.message_index_offsets, b.message_index_length, b.compression, b.compressed_size,
                  b.uncompressed_size);
}

std::string compareStatistics(const Statistics& s, const Statistics& counted) {
  auto differs = [](const char* field, std::uint64_t a, std::uint64_t b) {
    return std::string("Statistics.") + field + " is " + std::to_string(a) + ", the file holds " +
           std::to_string(b);
  };
  if (s.message_count != counted.message_count)
    return differs("message_count", s.message_count, counted.message_count);
  if (s.schema_count != counted.schema_count)
    return differs("schema_count", s.schema_count, counted.schema_count);
  if (s.channel_count != counted.channel_count)
    return differs("channel_count", s.channel_count, counted.channel_count);
  if (s.attachment_count != counted.attachment_count)
    return differs("attachment_count", s.attachment_count, counted.attachment_count);
  if (s.metadata_count != counted.metadata_count)
    return differs("metadata_count", s.metadata_count, counted.metadata_count);
  if (s.chunk_count != counted.chunk_count)
    return differs("chunk_count", s.chunk_count, counted.chunk_count);
  if (counted.message_count > 0 && (s.message_start_time != counted.message_start_time ||
                                    s.message_end_time != counted.message_end_time))
    return "Statistics: message times differ from the messages'";
  auto count = [](const std::map<std::uint16_t, std::uint64_t>& m, std::uint16_t id) {
    const auto it = m.find(id);
    return it == m.end() ? std::uint64_t{0} : it->second;
  };
  for (const auto* m : {&s.channel_message_counts, &counted.channel_message_counts})
    for (const auto& [id, n] : *m)
      if (count(s.channel_message_counts, id) != count(counted.channel_message_counts, id))
        return "Statistics: channel " + std::to_string(id) + " has " +
               std::to_string(count(s.channel_message_counts, id)) + " messages, the file " +
               std::to_string(count(counted.channel_message_counts, id));
  return {};
}

void count(Statistics& s, const Message& m) {
  if (s.message_count == 0 || m.log_time < s.message_start_time) s.message_start_time = m.log_time;
  if (s.message_count == 0 || m.log_time > s.message_end_time) s.message_end_time = m.log_time;
  ++s.message_count;
  ++s.channel_message_counts[m.channel_id];
}

}  // namespace

ScanResult McapReader::scan(const ScanVisitor& visitor) {
  ScanResult r;
  Definitions defs{r.schemas, r.channels};
  std::string head, content, records;
  enum class Section { kData, kSummary, kSummaryOffsets } section = Section::kData;
  std::uint64_t pos = 0;
  std::uint32_t data_crc = 0, summary_crc = 0;
  std::uint64_t summary_start = 0, summary_offset_start = 0;
  // The last chunk (for its message indexes) and the summary's records.
  std::vector<ChunkMessage> chunk_messages;
  bool after_chunk = false;
  std::vector<ChunkIndex> summary_chunks;
  std::vector<AttachmentIndex> summary_attachments;
  std::vector<MetadataIndex> summary_metadata;
  struct SummaryRecord {
    std::uint64_t offset, length;
    std::uint8_t op;
  };
  std::vector<SummaryRecord> summary_records;
  std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t, std::uint64_t>> groups;

  auto deliver = [&](const Message& m) {
    count(r.statistics, m);
    if (visitor.message) visitor.message(m);
  };

  try {
    if (size_ < kMagic.size()) fault(0, "not an MCAP file: " + std::to_string(size_) + " bytes");
    readAt(fd_, 0, kMagic.size(), head);
    if (!isMagic(head)) fault(0, "not an MCAP file: the magic bytes are missing");
    data_crc = bytes::crc32(head);
    pos = kMagic.size();
    r.good_bytes = pos;
    bool first = true;
    while (true) {
      if (pos == size_) fault(pos, "the file ends here, before its Footer (cut short)");
      if (size_ - pos < kRecordHead) fault(pos, "the file ends inside a record head (cut short)");
      readAt(fd_, pos, kRecordHead, head);
      Cursor h(head, pos);
      const std::uint8_t op = h.u8("opcode");
      const std::uint64_t len = h.u64("length");
      const std::string name = opcodeName(op);
      const std::uint64_t left = size_ - pos - kRecordHead;
      if (op == 0 || (op > 0x0F && op < 0x80)) fault(pos, "unknown opcode " + std::to_string(op));
      if (len > left)
        fault(pos, name + " record of " + std::to_string(len) + " bytes, but the file has " +
                       std::to_string(left) + " after its head (cut short?)");
      const std::uint64_t limit = static_cast<Opcode>(op) == Opcode::kChunk
                                      ? options_.max_chunk_bytes + 4096
                                      : options_.max_record_bytes;
      if (len > limit)
        fault(pos, name + " record of " + std::to_string(len) +
                       " bytes exceeds the reader's limit of " + std::to_string(limit));
      if (first && static_cast<Opcode>(op) != Opcode::kHeader)
        fault(pos, "the first record is a " + name + ", not a Header");
      readAt(fd_, pos + kRecordHead, len, content);
      Cursor c(content, pos + kRecordHead);
      const std::uint64_t next = pos + kRecordHead + len;
      auto require = [&](Section s, const char* where) {
        if (section != s) fault(pos, "a " + name + " record has no place in the " + where);
      };
      const char* here = section == Section::kData      ? "data section"
                         : section == Section::kSummary ? "summary section"
                                                        : "summary offset section";
      if (static_cast<Opcode>(op) != Opcode::kMessageIndex) after_chunk = false;
      if (section != Section::kData && static_cast<Opcode>(op) != Opcode::kFooter) {
        summary_crc = bytes::crc32(content, bytes::crc32(head, summary_crc));
        if (static_cast<Opcode>(op) == Opcode::kSummaryOffset) {
          if (section == Section::kSummary) summary_offset_start = pos;
          section = Section::kSummaryOffsets;
        } else if (section == Section::kSummaryOffsets) {
          fault(pos, "a " + name + " record after the summary offset section began");
        }
        summary_records.push_back({pos, kRecordHead + len, op});
      }
      switch (static_cast<Opcode>(op)) {
        case Opcode::kHeader:
          if (!first) fault(pos, "a second Header");
          r.header.profile = c.string("Header.profile");
          r.header.library = c.string("Header.library");
          break;
        case Opcode::kSchema: {
          const Schema s = parseSchema(c);
          if (section == Section::kData) {
            defs.add(s, c);
            if (visitor.schema) visitor.schema(s);
          } else if (const auto [it, fresh] = r.schemas.emplace(s.id, s);
                     !fresh && !sameSchema(it->second, s)) {
            fault(pos, "the summary's Schema " + std::to_string(s.id) +
                           " differs from the data section's");
          }
          break;
        }
        case Opcode::kChannel: {
          const Channel ch = parseChannel(c);
          if (section == Section::kData) {
            defs.add(ch, c);
            if (visitor.channel) visitor.channel(ch);
          } else if (const auto [it, fresh] = r.channels.emplace(ch.id, ch);
                     !fresh && !sameChannel(it->second, ch)) {
            fault(pos, "the summary's Channel " + std::to_string(ch.id) +
                           " differs from the data section's");
          }
          break;
        }
        case Opcode::kMessage: {
          require(Section::kData, here);
          // A chunked file keeps every message in its chunks (the specification's rule when
          // chunks are indexed): a Message between chunks is damage, e.g. a flipped opcode.
          if (!r.chunks.empty()) fault(pos, "a Message outside the chunks of a chunked file");
          const Message m = parseMessage(c);
          if (!r.channels.count(m.channel_id))
            fault(pos, "Message on channel " + std::to_string(m.channel_id) +
                           ", which is not defined before it");
          deliver(m);
          break;
        }
        case Opcode::kChunk: {
          require(Section::kData, here);
          ChunkIndex index;
          chunk_messages.clear();
          readChunkContent(content, pos + kRecordHead, options_, records, &defs, r.channels,
                           &visitor, deliver, index, chunk_messages);
          index.chunk_start_offset = pos;
          index.chunk_length = kRecordHead + len;
          r.chunks.push_back(std::move(index));
          ++r.statistics.chunk_count;
          after_chunk = true;
          break;
        }
        case Opcode::kMessageIndex: {
          require(Section::kData, here);
          if (!after_chunk) fault(pos, "a Message Index that does not follow a chunk");
          checkMessageIndex(c, chunk_messages, r.chunks.back().message_index_offsets, pos);
          r.chunks.back().message_index_length += kRecordHead + len;
          after_chunk = true;
          break;
        }
        case Opcode::kAttachment: {
          require(Section::kData, here);
          Attachment a;
          a.log_time = c.u64("Attachment.log_time");
          a.create_time = c.u64("Attachment.create_time");
          a.name = c.string("Attachment.name");
          a.media_type = c.string("Attachment.media_type");
          const std::uint64_t n = c.u64("Attachment.data");
          a.data = std::string(c.bytes(n, "Attachment.data"));
          const std::uint64_t crc_at = c.offset() - (pos + kRecordHead);
          const std::uint32_t crc = c.u32("Attachment.crc");
          if (crc != 0 && bytes::crc32(std::string_view(content).substr(0, crc_at)) != crc)
            fault(pos, "Attachment '" + a.name + "': CRC mismatch");
          r.attachments.push_back({pos, kRecordHead + len, a.log_time, a.create_time, a.data.size(),
                                   a.name, a.media_type});
          ++r.statistics.attachment_count;
          if (visitor.attachment) visitor.attachment(a);
          break;
        }
        case Opcode::kMetadata: {
          require(Section::kData, here);
          Metadata m;
          m.name = c.string("Metadata.name");
          m.metadata = c.stringMap("Metadata.metadata");
          r.metadata.push_back({pos, kRecordHead + len, m.name});
          ++r.statistics.metadata_count;
          if (visitor.metadata) visitor.metadata(m);
          break;
        }
        case Opcode::kDataEnd: {
          require(Section::kData, here);
          const std::uint32_t crc = c.u32("Data End.data_section_crc");
          if (crc != 0 && crc != data_crc)
            fault(pos, "Data End: the data section's CRC is " + std::to_string(data_crc) +
                           ", the file says " + std::to_string(crc));
          section = Section::kSummary;
          summary_start = next;
          break;
        }
        case Opcode::kChunkIndex: {
          require(Section::kSummary, here);
          ChunkIndex i;
          i.message_start_time = c.u64("Chunk Index.message_start_time");
          i.message_end_time = c.u64("Chunk Index.message_end_time");
          i.chunk_start_offset = c.u64("Chunk Index.chunk_start_offset");
          i.chunk_length = c.u64("Chunk Index.chunk_length");
          const std::uint32_t n = c.u32("Chunk Index.message_index_offsets");
          const std::uint64_t map_at = c.offset();
          Cursor m(c.bytes(n, "Chunk Index.message_index_offsets"), map_at);
          while (m.left() > 0) {
            const std::uint16_t id = m.u16("Chunk Index.message_index_offsets");
            i.message_index_offsets[id] = m.u64("Chunk Index.message_index_offsets");
          }
          i.message_index_length = c.u64("Chunk Index.message_index_length");
          i.compression = c.string("Chunk Index.compression");
          i.compressed_size = c.u64("Chunk Index.compressed_size");
          i.uncompressed_size = c.u64("Chunk Index.uncompressed_size");
          summary_chunks.push_back(std::move(i));
          break;
        }
        case Opcode::kAttachmentIndex: {
          require(Section::kSummary, here);
          AttachmentIndex i;
          i.offset = c.u64("Attachment Index.offset");
          i.length = c.u64("Attachment Index.length");
          i.log_time = c.u64("Attachment Index.log_time");
          i.create_time = c.u64("Attachment Index.create_time");
          i.data_size = c.u64("Attachment Index.data_size");
          i.name = c.string("Attachment Index.name");
          i.media_type = c.string("Attachment Index.media_type");
          summary_attachments.push_back(std::move(i));
          break;
        }
        case Opcode::kMetadataIndex: {
          require(Section::kSummary, here);
          MetadataIndex i;
          i.offset = c.u64("Metadata Index.offset");
          i.length = c.u64("Metadata Index.length");
          i.name = c.string("Metadata Index.name");
          summary_metadata.push_back(std::move(i));
          break;
        }
        case Opcode::kStatistics: {
          require(Section::kSummary, here);
          Statistics s;
          s.message_count = c.u64("Statistics.message_count");
          s.schema_count = c.u16("Statistics.schema_count");
          s.channel_count = c.u32("Statistics.channel_count");
          s.attachment_count = c.u32("Statistics.attachment_count");
          s.metadata_count = c.u32("Statistics.metadata_count");
          s.chunk_count = c.u32("Statistics.chunk_count");
          s.message_start_time = c.u64("Statistics.message_start_time");
          s.message_end_time = c.u64("Statistics.message_end_time");
          const std::uint32_t n = c.u32("Statistics.channel_message_counts");
          const std::uint64_t map_at = c.offset();
          Cursor m(c.bytes(n, "Statistics.channel_message_counts"), map_at);
          while (m.left() > 0) {
            const std::uint16_t id = m.u16("Statistics.channel_message_counts");
            s.channel_message_counts[id] = m.u64("Statistics.channel_message_counts");
          }
          if (r.summary_statistics) fault(pos, "a second Statistics record");
          r.summary_statistics = s;
          break;
        }
        case Opcode::kSummaryOffset: {
          const std::uint8_t group = c.u8("Summary Offset.group_opcode");
          const std::uint64_t start = c.u64("Summary Offset.group_start");
          const std::uint64_t length = c.u64("Summary Offset.group_length");
          groups.emplace_back(group, start, length, pos);
          break;
        }
        case Opcode::kFooter: {
          if (section == Section::kData) fault(pos, "a Footer before Data End");
          const std::uint64_t s_start = c.u64("Footer.summary_start");
          const std::uint64_t s_offset_start = c.u64("Footer.summary_offset_start");
          const std::uint32_t crc = c.u32("Footer.summary_crc");
          const bool has_summary = summary_start != pos;
          if (s_start != (has_summary ? summary_start : 0))
            fault(pos, "Footer.summary_start is " + std::to_string(s_start) +
                           ", the summary starts at " + std::to_string(summary_start));
          if (s_offset_start != summary_offset_start)
            fault(pos, "Footer.summary_offset_start is " + std::to_string(s_offset_start) +
                           ", the summary offset section starts at " +
                           std::to_string(summary_offset_start));
          if (crc != 0) {
            const std::uint32_t actual = bytes::crc32(std::string_view(content).substr(0, 16),
                                                      bytes::crc32(head, summary_crc));
            if (actual != crc)
              fault(pos, "Footer: the summary's CRC is " + std::to_string(actual) +
                             ", the footer says " + std::to_string(crc));
          }
          break;
        }
      }
      // (A chunk's content is checked whole by readChunkContent; Header and Footer may grow.)
      if (c.left() != 0 && static_cast<Opcode>(op) != Opcode::kHeader &&
          static_cast<Opcode>(op) != Opcode::kFooter && static_cast<Opcode>(op) != Opcode::kChunk &&
          op < 0x80)
        fault(c.offset(), name + ": " + std::to_string(c.left()) + " bytes left over");
      if (section == Section::kData && static_cast<Opcode>(op) != Opcode::kDataEnd)
        data_crc = bytes::crc32(content, bytes::crc32(head, data_crc));
      first = false;
      pos = next;
      r.good_bytes = pos;
      if (static_cast<Opcode>(op) == Opcode::kFooter) break;
    }

    // The closing magic, and nothing after it.
    if (size_ - pos < kMagic.size()) fault(pos, "the closing magic bytes are missing");
    readAt(fd_, pos, kMagic.size(), head);
    if (!isMagic(head)) fault(pos, "the closing magic bytes are wrong");
    if (size_ != pos + kMagic.size())
      fault(pos + kMagic.size(),
            std::to_string(size_ - pos - kMagic.size()) + " bytes after the closing magic");

    // The summary against the data.
    if (r.summary_statistics) {
      r.statistics.schema_count = static_cast<std::uint16_t>(r.schemas.size());
      r.statistics.channel_count = static_cast<std::uint32_t>(r.channels.size());
      if (const std::string e = compareStatistics(*r.summary_statistics, r.statistics); !e.empty())
        fault(summary_start, e);
    }
    if (!summary_chunks.empty()) {
      if (summary_chunks.size() != r.chunks.size())
        fault(summary_start, "the summary indexes " + std::to_string(summary_chunks.size()) +
                                 " chunks, the file holds " + std::to_string(r.chunks.size()));
      for (std::size_t i = 0; i < r.chunks.size(); ++i)
        if (!sameChunkIndex(summary_chunks[i], r.chunks[i]))
          fault(r.chunks[i].chunk_start_offset,
                "the summary's Chunk Index " + std::to_string(i) + " does not match this chunk");
    }
    auto sameAttachment = [](const AttachmentIndex& a, const AttachmentIndex& b) {
      return std::tie(a.offset, a.length, a.log_time, a.create_time, a.data_size, a.name,
                      a.media_type) == std::tie(b.offset, b.length, b.log_time, b.create_time,
                                                b.data_size, b.name, b.media_type);
    };
    if (!summary_attachments.empty() &&
        !std::equal(summary_attachments.begin(), summary_attachments.end(), r.attachments.begin(),
                    r.attachments.end(), sameAttachment))
      fault(summary_start, "the summary's Attachment Index records do not match the attachments");
    auto sameMetadata = [](const MetadataIndex& a, const MetadataIndex& b) {
      return std::tie(a.offset, a.length, a.name) == std::tie(b.offset, b.length, b.name);
    };
    if (!summary_metadata.empty() &&
        !std::equal(summary_metadata.begin(), summary_metadata.end(), r.metadata.begin(),
                    r.metadata.end(), sameMetadata))
      fault(summary_start, "the summary's Metadata Index records do not match the metadata");
    // Each summary offset names a run of records of its opcode, exactly.
    for (const auto& [group, start, length, at] : groups) {
      std::uint64_t covered = 0;
      bool aligned = false;
      for (const SummaryRecord& s : summary_records) {
        if (s.offset == start) aligned = true;
        if (s.offset >= start && s.offset < start + length) {
          if (s.op != group) fault(at, "Summary Offset: its group holds another opcode");
          covered += s.length;
        }
      }
      if (!aligned || covered != length)
        fault(at, "Summary Offset: its group does not cover whole records");
    }
    r.complete = true;
    r.good_bytes = size_;
  } catch (const DecodeFault& f) {
    r.fault = ReadFault{f.offset, f.what};
  }
  r.statistics.schema_count = static_cast<std::uint16_t>(r.schemas.size());
  r.statistics.channel_count = static_cast<std::uint32_t>(r.channels.size());
  schemas_ = r.schemas;
  channels_ = r.channels;
  return r;
}

std::optional<ReadFault> McapReader::readChunk(const ChunkIndex& chunk,
                                               const std::function<void(const Message&)>& message) {
  try {
    if (chunk.chunk_length < kRecordHead || chunk.chunk_start_offset > size_ ||
        chunk.chunk_length > size_ - chunk.chunk_start_offset)
      fault(chunk.chunk_start_offset,
            "no chunk of " + std::to_string(chunk.chunk_length) + " bytes fits here in the file");
    std::string head, content, records;
    readAt(fd_, chunk.chunk_start_offset, kRecordHead, head);
    Cursor h(head, chunk.chunk_start_offset);
    if (static_cast<Opcode>(h.u8("opcode")) != Opcode::kChunk)
      fault(chunk.chunk_start_offset, "not a Chunk record");
    const std::uint64_t len = h.u64("length");
    if (len + kRecordHead != chunk.chunk_length)
      fault(chunk.chunk_start_offset, "the Chunk's length differs from its index");
    if (len > options_.max_chunk_bytes + 4096)
      fault(chunk.chunk_start_offset, "Chunk record exceeds the reader's limit");
    readAt(fd_, chunk.chunk_start_offset + kRecordHead, len, content);
    ChunkIndex found;
    std::vector<ChunkMessage> messages;
    // The definitions scan() found; those inside this chunk must agree with them.
    std::map<std::uint16_t, Schema> schemas = schemas_;
    std::map<std::uint16_t, Channel> channels = channels_;
    Definitions defs{schemas, channels};
    readChunkContent(content, chunk.chunk_start_offset + kRecordHead, options_, records, &defs,
                     channels, nullptr, message, found, messages);
    return std::nullopt;
  } catch (const DecodeFault& f) {
    return ReadFault{f.offset, f.what};
  }
}

}  // namespace gpa::mcap
