// An MCAP writer (MCAP format version 0, written from the specification: no MCAP library is
// packaged for Debian). One thread at a time.
//
// Layout: magic, Header, then the data section: Attachment and Metadata records as they come, and
// Chunks (zstd, lz4 or uncompressed) holding the Schema, Channel and Message records, each chunk
// followed by one Message Index per channel in it (entries sorted by log time); Data End (with the
// data section's CRC); the summary section (Schema, Channel, Statistics, Chunk Index, Attachment
// Index and Metadata Index records, grouped by opcode); the summary offset section; Footer (with
// the summary's CRC); magic.
//
// Crash safety: a chunk and its message indexes reach the file in one write when the chunk is
// full (chunk_size uncompressed bytes), or at flush(); attachments and metadata at once. After the
// process dies (kill -9) the file holds every record written up to its last complete chunk, and a
// streaming reader reads them; only the summary and footer are missing.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "server/files/mcap/mcap_records.hpp"

namespace gpa::mcap {

struct WriterOptions {
  Compression compression = Compression::kZstd;
  std::size_t chunk_size = 1 << 20;  // uncompressed record bytes at which a chunk is closed
  int zstd_level = 1;                // 1: fast (JSON still shrinks several times)
  std::string profile;               // "": no well-known profile
  std::string library = "gpa-console";
};
std::string validate(const WriterOptions& options);  // empty when valid, else what is wrong

class McapWriter {
 public:
  // Creates (or truncates) the file and writes magic and Header. Throws McapError naming the
  // file on any I/O error, here and in every call below.
  McapWriter(const std::filesystem::path& path, WriterOptions options = {});
  ~McapWriter();  // close()s a file not yet closed (errors are dropped: call close() to see them)
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids from 1 up. A schema or channel reaches the file (in the current chunk) before the first
  // message that needs it.
  std::uint16_t addSchema(const std::string& name, const std::string& encoding,
                          const std::string& data);
  std::uint16_t addChannel(std::uint16_t schema_id, const std::string& topic,
                           const std::string& message_encoding, const StringMap& metadata = {});
  // Throws McapError for an unknown channel.
  void write(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
             std::uint64_t publish_time, std::string_view data);
  void write(const Message& m) {
    write(m.channel_id, m.sequence, m.log_time, m.publish_time, m.data);
  }
  void attach(const Attachment& a);
  void addMetadata(const Metadata& m);
  void flush();  // closes the current chunk (if it holds anything) and writes it
  void close();  // the last chunk, Data End, summary, footer; then the file is closed

  bool closed() const { return fd_ < 0; }
  const std::filesystem::path& path() const { return path_; }
  std::uint64_t bytesWritten() const { return offset_; }
  const Statistics& statistics() const { return stats_; }

 private:
  void writeOut(std::string_view bytes);  // to the file, whole, and into the data CRC
  void closeChunk();
  void ensureDefined(std::uint16_t channel_id);

  std::filesystem::path path_;
  WriterOptions options_;
  int fd_ = -1;
  std::uint64_t offset_ = 0;  // bytes written
  std::uint32_t data_crc_ = 0;
  std::vector<Schema> schemas_;
  std::vector<Channel> channels_;
  std::vector<bool> schema_written_, channel_written_;  // by id - 1: in the file already
  Statistics stats_;
  // The open chunk: its records and, per channel, (log time, offset in the records) of its
  // messages.
  std::string chunk_;
  std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>> chunk_index_;
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::string compressed_, out_;  // reused buffers
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<AttachmentIndex> attachment_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
};

}  // namespace gpa::mcap
