// MAVLink 2 message signing (signing.hpp): keys, the signature of a frame, the signer's
// timestamps and the verifier's replay protection. Hand-written from the MAVLink signing
// specification, because no MAVLink library is packaged for Debian or npm; SHA-256 is OpenSSL's
// (libcrypto's EVP interface).
#include "hardware/mavlink/signing.hpp"

#include <openssl/crypto.h>
#include <openssl/evp.h>

#include <algorithm>
#include <chrono>
#include <initializer_list>
#include <memory>
#include <span>
#include <stdexcept>

namespace gpa::mavlink {

namespace {

using Digest = std::array<std::uint8_t, 32>;

Digest sha256(std::initializer_list<std::span<const std::uint8_t>> parts) {
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(),
                                                                    &EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("SHA-256: OpenSSL could not start a digest");
  for (const auto& part : parts) {
    if (EVP_DigestUpdate(ctx.get(), part.data(), part.size()) != 1)
      throw std::runtime_error("SHA-256: OpenSSL could not digest the data");
  }
  Digest digest{};
  unsigned int length = 0;
  if (EVP_DigestFinal_ex(ctx.get(), digest.data(), &length) != 1 || length != digest.size())
    throw std::runtime_error("SHA-256: OpenSSL could not finish the digest");
  return digest;
}

// 2015-01-01 00:00:00 UTC, the signing timestamps' origin, in ns since the Unix epoch.
constexpr std::uint64_t kSigningEpochNs = 1'420'070'400ull * 1'000'000'000ull;
// One minute in signing units (10 us): how much older a new stream's first timestamp may be.
constexpr std::uint64_t kNewStreamSlack = 6'000'000;

}  // namespace

SigningKey keyFromPassphrase(std::string_view passphrase) {
  return sha256({{reinterpret_cast<const std::uint8_t*>(passphrase.data()), passphrase.size()}});
}

SigningKey keyFromHex(std::string_view hex) {
  SigningKey key{};
  if (hex.size() != 2 * key.size()) {
    throw std::invalid_argument("signing key: " + std::to_string(hex.size()) +
                                " characters, expected 64 hexadecimal digits");
  }
  for (std::size_t i = 0; i < hex.size(); ++i) {
    const char c = hex[i];
    int v = -1;
    if (c >= '0' && c <= '9') v = c - '0';
    if (c >= 'a' && c <= 'f') v = c - 'a' + 10;
    if (c >= 'A' && c <= 'F') v = c - 'A' + 10;
    if (v < 0) {
      throw std::invalid_argument(std::string("signing key: '") + c + "' at position " +
                                  std::to_string(i) + " is not a hexadecimal digit");
    }
    key[i / 2] = static_cast<std::uint8_t>(key[i / 2] << 4 | v);
  }
  return key;
}

std::uint64_t signingTimestamp(std::uint64_t unix_ns) {
  if (unix_ns < kSigningEpochNs) return 0;
  return std::min<std::uint64_t>((unix_ns - kSigningEpochNs) / 10'000, (1ull << 48) - 1);
}

std::array<std::uint8_t, 6> signature(const SigningKey& key, const Frame& frame) {
  if (frame.version != 2 || !frame.is_signed()) {
    throw std::invalid_argument(
        "signature: only a MAVLink 2 frame with the signed flag (0x01) carries one");
  }
  const std::vector<std::uint8_t> bytes = serialise(frame);
  // SHA-256(key || header || payload || checksum || link id || timestamp): all but the signature.
  const Digest digest = sha256({key, std::span<const std::uint8_t>(bytes).first(bytes.size() - 6)});
  std::array<std::uint8_t, 6> s{};
  std::copy_n(digest.begin(), s.size(), s.begin());
  return s;
}

Signer::Signer(const SigningKey& key, std::uint8_t link_id) : key_(key), link_id_(link_id) {}

std::vector<std::uint8_t> Signer::encode(const Message& message, const FrameHeader& header,
                                         std::uint64_t unix_ns) {
  if (header.version != 2) {
    throw std::invalid_argument(std::string(messageName(messageId(message))) +
                                ": only MAVLink 2 frames are signed, asked for version " +
                                std::to_string(header.version));
  }
  Frame frame;
  frame.incompat_flags = kIncompatSigned;
  frame.seq = header.seq;
  frame.sysid = header.sysid;
  frame.compid = header.compid;
  frame.msgid = messageId(message);
  frame.payload = encodePayload(message, 2);
  frame.link_id = link_id_;
  frame.timestamp = std::max(signingTimestamp(unix_ns), last_ + 1);
  frame.signature = signature(key_, frame);
  std::vector<std::uint8_t> bytes = serialise(frame);
  last_ = frame.timestamp;
  return bytes;
}

SignatureVerifier::SignatureVerifier(const SigningKey& key, bool require)
    : key_(key), require_(require) {}

std::string SignatureVerifier::verify(const Frame& frame) {
  if (!frame.is_signed()) return require_ ? "unsigned frame refused: signing is required" : "";
  const std::array<std::uint8_t, 6> expected = signature(key_, frame);
  if (CRYPTO_memcmp(expected.data(), frame.signature.data(), expected.size()) != 0)
    return "bad signature: a wrong key or an altered frame";
  const auto stream = std::make_tuple(frame.sysid, frame.compid, frame.link_id);
  const std::string which = "stream (sysid " + std::to_string(frame.sysid) + ", compid " +
                            std::to_string(frame.compid) + ", link " +
                            std::to_string(frame.link_id) + ")";
  const auto last = last_.find(stream);
  if (last == last_.end()) {
    if (frame.timestamp + kNewStreamSlack < newest_) {
      return "timestamp " + std::to_string(frame.timestamp) + " of the new " + which +
             " is more than a minute older than the newest accepted, " + std::to_string(newest_);
    }
  } else if (frame.timestamp <= last->second) {
    return "replayed or old timestamp " + std::to_string(frame.timestamp) + " on " + which +
           ", last accepted " + std::to_string(last->second);
  }
  last_[stream] = frame.timestamp;
  newest_ = std::max(newest_, frame.timestamp);
  return "";
}

std::vector<std::uint8_t> encodeOutgoing(std::optional<Signer>& signer, const Message& message,
                                         const FrameHeader& header) {
  if (!signer) return encodeFrame(message, header);
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  return signer->encode(message, header,
                        static_cast<std::uint64_t>(
                            std::chrono::duration_cast<std::chrono::nanoseconds>(now).count()));
}

}  // namespace gpa::mavlink
