// MCAP's primitive encodings (little-endian integers, u32-prefixed strings, u32-byte-length maps)
// both ways, CRC-32 (zlib's: the ISO-HDLC polynomial MCAP uses) and chunk compression (libzstd,
// liblz4's frame format). Internal to the writer and reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "server/files/mcap/mcap_records.hpp"

namespace gpa::mcap::bytes {

void putU8(std::string& out, std::uint8_t v);
void putU16(std::string& out, std::uint16_t v);
void putU32(std::string& out, std::uint32_t v);
void putU64(std::string& out, std::uint64_t v);
void putString(std::string& out, std::string_view s);  // u32 length + bytes
void putMap(std::string& out, const StringMap& m);     // u32 byte length + (key, value) strings
// <opcode><u64 length> of a record whose content is `content_length` bytes.
void putRecordHead(std::string& out, Opcode op, std::uint64_t content_length);

// A fault while decoding: where (the byte offset in the file) and what.
struct DecodeFault {
  std::uint64_t offset;
  std::string what;
};

// Reads a record's content field by field; each read checks that the bytes are there and throws
// DecodeFault naming the field and its file offset otherwise. Never allocates more than it has.
class Cursor {
 public:
  Cursor(std::string_view bytes, std::uint64_t file_offset) : bytes_(bytes), base_(file_offset) {}
  std::uint8_t u8(const char* field);
  std::uint16_t u16(const char* field);
  std::uint32_t u32(const char* field);
  std::uint64_t u64(const char* field);
  std::string string(const char* field);
  std::string_view bytes(std::uint64_t n, const char* field);  // n bytes, as a view
  std::string_view rest() { return bytes(left(), "rest"); }
  StringMap stringMap(const char* field);
  std::size_t left() const { return bytes_.size() - pos_; }
  std::uint64_t offset() const { return base_ + pos_; }   // in the file
  [[noreturn]] void fail(const std::string& what) const;  // at offset()

 private:
  void need(std::uint64_t n, const char* field) const;
  std::string_view bytes_;
  std::size_t pos_ = 0;
  std::uint64_t base_;
};

std::uint32_t crc32(std::string_view data, std::uint32_t crc = 0);  // crc: of the bytes before

// Compresses `in` into `out` (replaced). kNone copies.
void compress(Compression c, std::string_view in, std::string& out, int zstd_level);
// Decompresses exactly `size` bytes into `out` (replaced); "" or what is wrong (a corrupt frame,
// another size than declared).
std::string decompress(Compression c, std::string_view in, std::uint64_t size, std::string& out);

}  // namespace gpa::mcap::bytes
