// An MCAP reader that checks every record (MCAP format version 0, written from the
// specification) and names the byte offset of the first fault.
//
// scan() reads the file from its start, record by record, and checks: the magic at both ends; the
// Header first; each record's length against the bytes the file has; the opcodes (0x01..0x0F; the
// private range 0x80..0xFF is skipped, anything else is a fault); inside each chunk: its
// compression, its uncompressed size (against max_chunk_bytes, before any allocation), its CRC,
// that it holds only Schema, Channel and Message records, that messages name defined channels and
// lie within the chunk's time range; each Message Index against the messages of the chunk before
// it; the Data End's CRC of the data section; the Footer's summary offsets and summary CRC; and
// that the summary's Schema, Channel, Statistics, Chunk Index, Attachment Index and Metadata Index
// records agree with what the data section holds. Everything before the first fault is delivered
// (a chunk's messages once the chunk itself checks out), so a file cut short (a recorder killed
// mid-flight) reads up to its last complete chunk, with a fault saying where it ends.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "server/files/mcap/mcap_records.hpp"

namespace gpa::mcap {

struct ReadFault {
  std::uint64_t offset = 0;  // in the file
  std::string what;
};
std::string describe(const ReadFault& fault);  // "byte 1234: Chunk: CRC ..."

struct ReaderOptions {
  std::uint64_t max_chunk_bytes = 256ull << 20;    // a chunk's uncompressed records, at most
  std::uint64_t max_record_bytes = 1024ull << 20;  // any record outside chunks, at most
};

struct ScanVisitor {
  std::function<void(const Schema&)> schema;
  std::function<void(const Channel&)> channel;
  std::function<void(const Message&)> message;
  std::function<void(const Attachment&)> attachment;
  std::function<void(const Metadata&)> metadata;
};

struct ScanResult {
  Header header;
  std::optional<ReadFault> fault;  // the first fault: nothing at or after it was delivered
  bool complete = false;           // footer and closing magic read, summary checked: no fault
  std::uint64_t good_bytes = 0;    // the file checks out up to here (the end of a whole record)
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<ChunkIndex> chunks;  // the chunks as found, in file order
  std::vector<AttachmentIndex> attachments;
  std::vector<MetadataIndex> metadata;
  Statistics statistics;                         // counted while reading
  std::optional<Statistics> summary_statistics;  // the summary's, when it has them
};

class McapReader {
 public:
  // Opens the file; throws McapError naming it when it cannot be opened.
  explicit McapReader(const std::filesystem::path& path, ReaderOptions options = {});
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;

  std::uint64_t fileSize() const { return size_; }
  const std::filesystem::path& path() const { return path_; }

  ScanResult scan(const ScanVisitor& visitor = {});
  // The messages of one chunk (one of ScanResult::chunks), in the chunk's order, after scan():
  // the chunk is checked again (length, compression, CRC, records) against the definitions the
  // scan found.
  std::optional<ReadFault> readChunk(const ChunkIndex& chunk,
                                     const std::function<void(const Message&)>& message);

 private:
  std::filesystem::path path_;
  ReaderOptions options_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::map<std::uint16_t, Schema> schemas_;  // found by the last scan()
  std::map<std::uint16_t, Channel> channels_;
};

}  // namespace gpa::mcap
