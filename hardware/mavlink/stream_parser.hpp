// Frames out of a byte stream (a serial line or a run of UDP datagrams): hunts for a start byte
// (0xFD: v2, 0xFE: v1), reads the header, waits for the whole frame, checks its checksum with the
// message's CRC_EXTRA, and resynchronises after garbage, a bad checksum, a truncated frame, a
// length beyond the message's definition or an unknown incompatibility flag by starting again one
// byte after the rejected start byte, so a valid frame that follows garbage is still found. Frames
// of message ids the link does not know cannot be checked (their CRC_EXTRA is unknown): they are
// skipped whole and counted. Signatures are not checked here (SignatureVerifier, signing.hpp).
// Bounded memory: at most one frame (280 bytes) is buffered.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <vector>

#include "hardware/mavlink/codec.hpp"

namespace gpa::mavlink {

struct ParserCounters {
  std::uint64_t frames = 0;           // good frames handed out
  std::uint64_t bad_checksum = 0;     // start byte and header seen, checksum wrong
  std::uint64_t unknown_message = 0;  // well-formed frames of ids we do not know
  std::uint64_t bad_length = 0;       // a known id with a payload longer than its definition
  std::uint64_t bad_flags = 0;        // v2 incompatibility flags other than 0x01 (signed)
  std::uint64_t bytes_skipped = 0;    // bytes discarded while hunting for a start byte (a
                                      // rejected frame's start byte among them)
};

class StreamParser {
 public:
  // Appends bytes; complete frames become available through next().
  void feed(std::span<const std::uint8_t> bytes);
  // The next good frame, oldest first, if any.
  std::optional<Frame> next();
  const ParserCounters& counters() const { return counters_; }

 private:
  std::deque<std::uint8_t> buffer_;
  std::deque<Frame> frames_;
  ParserCounters counters_;
  void parse();
};

}  // namespace gpa::mavlink
