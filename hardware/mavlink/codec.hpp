// MAVLink framing, written from the MAVLink serialisation specification (no MAVLink library is
// packaged for Debian or npm): v2 frames (0xFD, incompatibility and compatibility flags, 24-bit
// message id, payload with trailing zeros truncated, CRC-16/MCRF4XX over the header and payload
// and the message's CRC_EXTRA, an optional 13-byte signature) and v1 frames (0xFE, read only, or
// written on request). Signing: signing.hpp.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "hardware/mavlink/messages.hpp"

namespace gpa::mavlink {

inline constexpr std::uint8_t kMagicV1 = 0xFE, kMagicV2 = 0xFD;
inline constexpr std::uint8_t kIncompatSigned = 0x01;
inline constexpr std::size_t kSignatureLength = 13;  // link id, 48-bit timestamp, 6-byte signature

// CRC-16/MCRF4XX (the "X.25" checksum of MAVLink): init 0xFFFF, reflected polynomial 0x8408, no
// final xor. Accumulate byte by byte or over a span.
std::uint16_t crcAccumulate(std::uint8_t byte, std::uint16_t crc);
std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc = 0xFFFF);

// One frame as it travels: header fields, the payload as sent (possibly truncated), the
// checksum and, when signed, the signature block.
struct Frame {
  int version = 2;  // 1 or 2
  std::uint8_t incompat_flags = 0, compat_flags = 0;
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0, compid = 0;
  std::uint32_t msgid = 0;
  std::vector<std::uint8_t> payload;  // as on the wire: its length is the frame's len byte
  std::uint16_t checksum = 0;
  bool is_signed() const { return (incompat_flags & kIncompatSigned) != 0; }
  std::uint8_t link_id = 0;     // signed frames only
  std::uint64_t timestamp = 0;  // signed: 10 us units since 2015-01-01 00:00 UTC (48 bits)
  std::array<std::uint8_t, 6> signature{};
};

// A frame that cannot be decoded into a message (std::invalid_argument): what() names the
// message and the fault ("COMMAND_ACK: payload of 12 bytes, at most 10", "message id 9999: not
// one the link knows").
class DecodeError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// The payload of a message in wire order, with trailing zero bytes truncated (v2; never below one
// byte), or untruncated base fields only (v1). std::invalid_argument naming the message and the
// field when a value does not fit ("STATUSTEXT.text: text of 51 characters, at most 50"), or for
// a version other than 1 or 2.
std::vector<std::uint8_t> encodePayload(const Message& message, int version = 2);
// The message of a frame's payload (a truncated payload, even an empty one, is zero-filled to the
// full length; a v1 payload leaves the extension fields at zero). Throws DecodeError.
Message decodePayload(std::uint32_t msgid, std::span<const std::uint8_t> payload);

struct FrameHeader {
  std::uint8_t seq = 0;
  std::uint8_t sysid = 0, compid = 0;
  int version = 2;
};
// The whole frame's bytes, unsigned. A v1 frame needs an id below 256 (std::invalid_argument).
std::vector<std::uint8_t> encodeFrame(const Message& message, const FrameHeader& header);
// The bytes of an already assembled Frame (its checksum recomputed; signed frames: signing.hpp).
// std::invalid_argument for an id we do not know (no CRC_EXTRA), a payload longer than the
// message's, unknown incompatibility flags, or flags on a v1 frame.
std::vector<std::uint8_t> serialise(const Frame& frame);

}  // namespace gpa::mavlink
