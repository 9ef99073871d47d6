// The records of MCAP format version 0 (the MCAP specification, "Records"), as our writer and
// reader exchange them. A file is
//   <magic> <Header> <data section> [<summary section>] [<summary offset section>] <Footer> <magic>
// and every record is <opcode u8> <content length u64> <content>, little-endian; strings are
// u32-length-prefixed UTF-8, byte arrays u32- (message data: the record's rest; chunk records and
// attachment data: u64-) prefixed, maps u32-byte-length-prefixed key/value pairs, times u64 ns.
// No MCAP library is packaged for Debian: writer and reader are written from the specification.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>

namespace gpa::mcap {

inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};
const char* opcodeName(std::uint8_t opcode);  // "Chunk", ...; "unknown" outside 0x01..0x0F

// A chunk's compression: "" (none), "zstd" (a Zstandard frame) or "lz4" (an LZ4 frame).
enum class Compression { kNone, kZstd, kLz4 };
const char* compressionName(Compression c);                        // "", "zstd", "lz4"
bool parseCompression(const std::string& name, Compression& out);  // also "none" for ""

using StringMap = std::map<std::string, std::string>;

struct Header {
  std::string profile;  // "" : no ROS profile (our messages are JSON with JSON Schemas)
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;        // 0 is reserved ("no schema")
  std::string name, encoding;  // e.g. "foxglove.RawImage", "jsonschema"
  std::string data;            // the schema itself (a JSON Schema's text)
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;          // 0: schemaless
  std::string topic, message_encoding;  // e.g. "/vehicle/state", "json"
  StringMap metadata;
};

struct Message {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0, publish_time = 0;  // ns
  std::string data;
};

struct Attachment {
  std::uint64_t log_time = 0, create_time = 0;  // ns
  std::string name, media_type;
  std::string data;
};

struct Metadata {
  std::string name;
  StringMap metadata;
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0, message_end_time = 0;
  std::uint64_t chunk_start_offset = 0, chunk_length = 0;  // the Chunk record, opcode included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;  // channel -> its Message Index
  std::uint64_t message_index_length = 0;  // the Message Index records after the chunk
  std::string compression;
  std::uint64_t compressed_size = 0, uncompressed_size = 0;
};

struct AttachmentIndex {
  std::uint64_t offset = 0, length = 0;  // the Attachment record, opcode included
  std::uint64_t log_time = 0, create_time = 0, data_size = 0;
  std::string name, media_type;
};

struct MetadataIndex {
  std::uint64_t offset = 0, length = 0;  // the Metadata record, opcode included
  std::string name;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0, attachment_count = 0, metadata_count = 0, chunk_count = 0;
  std::uint64_t message_start_time = 0, message_end_time = 0;  // 0, 0 without messages
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
};

// Thrown by the writer (a file that cannot be written, a bad call) and by the reader's callers'
// helpers; the reader itself reports faults as values (mcap_reader.hpp).
class McapError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gpa::mcap
