// MAVLink 2 message signing (the MAVLink signing specification): a 32-byte secret key; the
// signature of a frame is the first 6 bytes of SHA-256(key || header || payload || checksum ||
// link id || timestamp), timestamp in 10 us units since 2015-01-01 00:00 UTC, 48 bits
// little-endian. SHA-256 from OpenSSL's libcrypto (Debian's libssl-dev).
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <tuple>
#include <vector>

#include "hardware/mavlink/codec.hpp"

namespace gpa::mavlink {

using SigningKey = std::array<std::uint8_t, 32>;

// SHA-256 of a passphrase: the key node-mavlink, MAVProxy and QGroundControl derive from one.
SigningKey keyFromPassphrase(std::string_view passphrase);
// A key from 64 hexadecimal digits; std::invalid_argument naming the fault otherwise.
SigningKey keyFromHex(std::string_view hex);

// The timestamp of a wall-clock time (ns since the Unix epoch) in signing units.
std::uint64_t signingTimestamp(std::uint64_t unix_ns);

// The signature block's 6 signature bytes of a signed MAVLink 2 frame: over its bytes as
// serialise() writes them (header, payload, checksum, link id and timestamp as set).
// std::invalid_argument for a frame that is not a signed v2 frame.
std::array<std::uint8_t, 6> signature(const SigningKey& key, const Frame& frame);

// Signs outgoing frames: each one's timestamp is the wall clock, strictly increasing.
class Signer {
 public:
  Signer(const SigningKey& key, std::uint8_t link_id);
  // The whole signed frame's bytes (incompat flag set, checksum and signature computed); the
  // header's version must be 2 (std::invalid_argument).
  std::vector<std::uint8_t> encode(const Message& message, const FrameHeader& header,
                                   std::uint64_t unix_ns);

 private:
  SigningKey key_;
  std::uint8_t link_id_;
  std::uint64_t last_ = 0;
};

// The bytes of an outgoing frame: signed by `signer` with the wall clock's timestamp when there is
// one, else unsigned.
std::vector<std::uint8_t> encodeOutgoing(std::optional<Signer>& signer, const Message& message,
                                         const FrameHeader& header);

// Checks incoming frames: the signature must match the key and the timestamp must be newer than
// the last accepted one of the same (sysid, compid, link id) stream (replays refused); a new
// stream's first timestamp may be at most one minute older than the newest accepted on any stream
// (the signing specification's rule). With `require` set, unsigned frames are refused too.
// verify() returns "" or why refused; a refused frame changes nothing.
class SignatureVerifier {
 public:
  SignatureVerifier(const SigningKey& key, bool require);
  std::string verify(const Frame& frame);

 private:
  SigningKey key_;
  bool require_;
  std::map<std::tuple<std::uint8_t, std::uint8_t, std::uint8_t>, std::uint64_t> last_;
  std::uint64_t newest_ = 0;  // the newest timestamp accepted on any stream
};

}  // namespace gpa::mavlink
