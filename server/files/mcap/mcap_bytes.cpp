#include "server/files/mcap/mcap_bytes.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <memory>

namespace gpa::mcap {

const char* opcodeName(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return "Header";
    case Opcode::kFooter:
      return "Footer";
    case Opcode::kSchema:
      return "Schema";
    case Opcode::kChannel:
      return "Channel";
    case Opcode::kMessage:
      return "Message";
    case Opcode::kChunk:
      return "Chunk";
    case Opcode::kMessageIndex:
      return "Message Index";
    case Opcode::kChunkIndex:
      return "Chunk Index";
    case Opcode::kAttachment:
      return "Attachment";
    case Opcode::kAttachmentIndex:
      return "Attachment Index";
    case Opcode::kStatistics:
      return "Statistics";
    case Opcode::kMetadata:
      return "Metadata";
    case Opcode::kMetadataIndex:
      return "Metadata Index";
    case Opcode::kSummaryOffset:
      return "Summary Offset";
    case Opcode::kDataEnd:
      return "Data End";
  }
  return "unknown";
}

const char* compressionName(Compression c) {
  switch (c) {
    case Compression::kNone:
      return "";
    case Compression::kZstd:
      return "zstd";
    case Compression::kLz4:
      return "lz4";
  }
  return "";
}

bool parseCompression(const std::string& name, Compression& out) {
  if (name.empty() || name == "none")
    out = Compression::kNone;
  else if (name == "zstd")
    out = Compression::kZstd;
  else if (name == "lz4")
    out = Compression::kLz4;
  else
    return false;
  return true;
}

namespace bytes {

void putU8(std::string& out, std::uint8_t v) { out.push_back(static_cast<char>(v)); }
void putU16(std::string& out, std::uint16_t v) {
  for (int i = 0; i < 2; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void putU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void putString(std::string& out, std::string_view s) {
  putU32(out, static_cast<std::uint32_t>(s.size()));
  out.append(s);
}
void putMap(std::string& out, const StringMap& m) {
  std::uint64_t length = 0;
  for (const auto& [k, v] : m) length += 8 + k.size() + v.size();
  putU32(out, static_cast<std::uint32_t>(length));
  for (const auto& [k, v] : m) {
    putString(out, k);
    putString(out, v);
  }
}
void putRecordHead(std::string& out, Opcode op, std::uint64_t content_length) {
  putU8(out, static_cast<std::uint8_t>(op));
  putU64(out, content_length);
}

void Cursor::need(std::uint64_t n, const char* field) const {
  if (n > left())
    fail(std::string(field) + ": needs " + std::to_string(n) + " bytes, the record has " +
         std::to_string(left()) + " left");
}
void Cursor::fail(const std::string& what) const { throw DecodeFault{offset(), what}; }

std::uint8_t Cursor::u8(const char* field) {
  need(1, field);
  return static_cast<std::uint8_t>(bytes_[pos_++]);
}
std::uint16_t Cursor::u16(const char* field) {
  need(2, field);
  std::uint16_t v = 0;
  for (int i = 0; i < 2; ++i)
    v |= static_cast<std::uint16_t>(static_cast<std::uint8_t>(bytes_[pos_ + i]) << (8 * i));
  pos_ += 2;
  return v;
}
std::uint32_t Cursor::u32(const char* field) {
  need(4, field);
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<std::uint8_t>(bytes_[pos_ + i])) << (8 * i);
  pos_ += 4;
  return v;
}
std::uint64_t Cursor::u64(const char* field) {
  need(8, field);
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(static_cast<std::uint8_t>(bytes_[pos_ + i])) << (8 * i);
  pos_ += 8;
  return v;
}
std::string_view Cursor::bytes(std::uint64_t n, const char* field) {
  need(n, field);
  const std::string_view v = bytes_.substr(pos_, n);
  pos_ += n;
  return v;
}
std::string Cursor::string(const char* field) {
  const std::uint32_t n = u32(field);
  return std::string(bytes(n, field));
}
StringMap Cursor::stringMap(const char* field) {
  const std::uint32_t n = u32(field);
  const std::uint64_t start = offset();
  Cursor inner(bytes(n, field), start);
  StringMap m;
  while (inner.left() > 0) {
    std::string key = inner.string(field);
    std::string value = inner.string(field);
    m[std::move(key)] = std::move(value);
  }
  return m;
}

std::uint32_t crc32(std::string_view data, std::uint32_t crc) {
  return static_cast<std::uint32_t>(
      ::crc32_z(crc, reinterpret_cast<const Bytef*>(data.data()), data.size()));
}

void compress(Compression c, std::string_view in, std::string& out, int zstd_level) {
  switch (c) {
    case Compression::kNone:
      out.assign(in);
      return;
    case Compression::kZstd: {
      out.resize(ZSTD_compressBound(in.size()));
      const std::size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), zstd_level);
      if (ZSTD_isError(n)) throw McapError(std::string("zstd: ") + ZSTD_getErrorName(n));
      out.resize(n);
      return;
    }
    case Compression::kLz4: {
      LZ4F_preferences_t prefs{};
      prefs.frameInfo.contentSize = in.size();  // readers may check the size up front
      out.resize(LZ4F_compressFrameBound(in.size(), &prefs));
      const std::size_t n =
          LZ4F_compressFrame(out.data(), out.size(), in.data(), in.size(), &prefs);
      if (LZ4F_isError(n)) throw McapError(std::string("lz4: ") + LZ4F_getErrorName(n));
      out.resize(n);
      return;
    }
  }
}

std::string decompress(Compression c, std::string_view in, std::uint64_t size, std::string& out) {
  switch (c) {
    case Compression::kNone:
      if (in.size() != size)
        return "uncompressed_size " + std::to_string(size) + " differs from the records' " +
               std::to_string(in.size()) + " bytes";
      out.assign(in);
      return {};
    case Compression::kZstd: {
      const unsigned long long declared = ZSTD_getFrameContentSize(in.data(), in.size());
      if (declared == ZSTD_CONTENTSIZE_ERROR) return "zstd: not a Zstandard frame";
      if (declared != ZSTD_CONTENTSIZE_UNKNOWN && declared != size)
        return "zstd: the frame holds " + std::to_string(declared) + " bytes, the chunk says " +
               std::to_string(size);
      out.resize(size);
      const std::size_t n = ZSTD_decompress(out.data(), out.size(), in.data(), in.size());
      if (ZSTD_isError(n)) return std::string("zstd: ") + ZSTD_getErrorName(n);
      if (n != size)
        return "zstd: " + std::to_string(n) + " bytes decompressed, the chunk says " +
               std::to_string(size);
      return {};
    }
    case Compression::kLz4: {
      LZ4F_dctx* raw = nullptr;
      if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION)))
        return "lz4: cannot create a decompression context";
      const std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(
          raw, &LZ4F_freeDecompressionContext);
      out.resize(size);
      std::size_t produced = 0, consumed = 0;
      while (true) {
        std::size_t dst = out.size() - produced, src = in.size() - consumed;
        const std::size_t hint = LZ4F_decompress(ctx.get(), out.data() + produced, &dst,
                                                 in.data() + consumed, &src, nullptr);
        if (LZ4F_isError(hint)) return std::string("lz4: ") + LZ4F_getErrorName(hint);
        produced += dst;
        consumed += src;
        if (hint == 0) break;  // the frame is complete
        if (src == 0 && dst == 0)
          return produced == out.size()
                     ? "lz4: the frame holds more than the chunk's uncompressed_size " +
                           std::to_string(size)
                     : "lz4: the frame ends early";
      }
      if (produced != size)
        return "lz4: " + std::to_string(produced) + " bytes decompressed, the chunk says " +
               std::to_string(size);
      if (consumed != in.size()) return "lz4: bytes after the end of the frame";
      return {};
    }
  }
  return "unknown compression";
}

}  // namespace bytes
}  // namespace gpa::mcap
