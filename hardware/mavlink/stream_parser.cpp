// The resynchronising MAVLink frame parser (stream_parser.hpp). Hand-written from the MAVLink
// serialisation specification, because no MAVLink library is packaged for Debian or npm.
#include "hardware/mavlink/stream_parser.hpp"

#include <algorithm>

namespace gpa::mavlink {

namespace {
constexpr std::size_t kHeaderV1 = 6, kHeaderV2 = 10, kChecksum = 2;
}  // namespace

void StreamParser::feed(std::span<const std::uint8_t> bytes) {
  // A byte at a time, so that the buffer never holds more than the frame being read.
  for (std::uint8_t b : bytes) {
    buffer_.push_back(b);
    parse();
  }
}

std::optional<Frame> StreamParser::next() {
  if (frames_.empty()) return std::nullopt;
  Frame frame = std::move(frames_.front());
  frames_.pop_front();
  return frame;
}

void StreamParser::parse() {
  // Refuses the frame that starts at the buffer's front: hunting resumes at the next byte.
  const auto reject = [this](std::uint64_t& counter) {
    ++counter;
    buffer_.pop_front();
    ++counters_.bytes_skipped;
  };
  while (!buffer_.empty()) {
    const std::uint8_t magic = buffer_[0];
    if (magic != kMagicV1 && magic != kMagicV2) {
      buffer_.pop_front();
      ++counters_.bytes_skipped;
      continue;
    }
    const bool v2 = magic == kMagicV2;
    if (v2 && buffer_.size() >= 3 && (buffer_[2] & ~kIncompatSigned) != 0) {
      reject(counters_.bad_flags);
      continue;
    }
    const std::size_t header = v2 ? kHeaderV2 : kHeaderV1;
    if (buffer_.size() < header) return;
    const std::size_t len = buffer_[1];
    const std::uint32_t msgid = v2 ? std::uint32_t{buffer_[7]} | std::uint32_t{buffer_[8]} << 8 |
                                         std::uint32_t{buffer_[9]} << 16
                                   : std::uint32_t{buffer_[5]};
    const bool is_signed = v2 && (buffer_[2] & kIncompatSigned) != 0;
    const std::size_t total = header + len + kChecksum + (is_signed ? kSignatureLength : 0);
    const MessageInfo* info = messageInfo(msgid);
    if (info && len > info->max_length) {
      reject(counters_.bad_length);
      continue;
    }
    if (buffer_.size() < total) return;
    if (!info) {  // cannot be checked: skipped whole
      buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
      ++counters_.unknown_message;
      continue;
    }
    std::uint16_t crc = 0xFFFF;
    for (std::size_t i = 1; i < header + len; ++i) crc = crcAccumulate(buffer_[i], crc);
    crc = crcAccumulate(info->crc_extra, crc);
    const auto sent =
        static_cast<std::uint16_t>(buffer_[header + len] | buffer_[header + len + 1] << 8);
    if (crc != sent) {
      reject(counters_.bad_checksum);
      continue;
    }
    Frame frame;
    frame.version = v2 ? 2 : 1;
    if (v2) {
      frame.incompat_flags = buffer_[2];
      frame.compat_flags = buffer_[3];
    }
    frame.seq = buffer_[v2 ? 4 : 2];
    frame.sysid = buffer_[v2 ? 5 : 3];
    frame.compid = buffer_[v2 ? 6 : 4];
    frame.msgid = msgid;
    frame.payload.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(header),
                         buffer_.begin() + static_cast<std::ptrdiff_t>(header + len));
    frame.checksum = sent;
    if (is_signed) {
      const std::size_t at = header + len + kChecksum;
      frame.link_id = buffer_[at];
      for (std::size_t i = 0; i < 6; ++i)
        frame.timestamp |= std::uint64_t{buffer_[at + 1 + i]} << (8 * i);
      for (std::size_t i = 0; i < frame.signature.size(); ++i)
        frame.signature[i] = buffer_[at + 7 + i];
    }
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(total));
    frames_.push_back(std::move(frame));
    ++counters_.frames;
  }
}

}  // namespace gpa::mavlink
