// MAVLink framing (codec.hpp): the checksum, payloads in wire order with MAVLink 2's truncation of
// trailing zeros, and the bytes of v1 and v2 frames, all from the messages' definitions
// (messages.cpp). Hand-written from the MAVLink serialisation specification, because no MAVLink
// library is packaged for Debian or npm.
#include "hardware/mavlink/codec.hpp"

#include <algorithm>
#include <cstdio>
#include <string>

#include "hardware/mavlink/definition.hpp"

namespace gpa::mavlink {

namespace {

std::string hex2(unsigned value) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02X", value & 0xFFu);
  return s;
}

std::string nameOf(std::uint32_t msgid) {
  const char* name = messageName(msgid);
  return name ? std::string(name) : "message id " + std::to_string(msgid);
}

}  // namespace

std::uint16_t crcAccumulate(std::uint8_t byte, std::uint16_t crc) {
  crc ^= byte;
  for (int bit = 0; bit < 8; ++bit)
    crc = (crc & 1) ? static_cast<std::uint16_t>((crc >> 1) ^ 0x8408) : (crc >> 1);
  return crc;
}

std::uint16_t crc16(std::span<const std::uint8_t> bytes, std::uint16_t crc) {
  for (std::uint8_t b : bytes) crc = crcAccumulate(b, crc);
  return crc;
}

std::vector<std::uint8_t> encodePayload(const Message& message, int version) {
  const detail::Definition& d = detail::definition(message);
  if (version != 1 && version != 2) {
    throw std::invalid_argument(std::string(d.info.name) + ": MAVLink version " +
                                std::to_string(version) + ", expected 1 or 2");
  }
  std::vector<std::uint8_t> payload(d.info.max_length, 0);
  std::visit(
      [&](const auto& m) {
        for (const detail::WireField& w : d.wire) {
          const detail::FieldDef& f = d.fields[w.field];
          try {
            f.put(&m, payload.data() + w.offset);
          } catch (const std::invalid_argument& e) {
            throw std::invalid_argument(std::string(d.info.name) + "." + f.name + ": " + e.what());
          }
        }
      },
      message);
  if (version == 1) {
    payload.resize(d.info.min_length);  // the base fields alone, never truncated
  } else {
    while (payload.size() > 1 && payload.back() == 0) payload.pop_back();
  }
  return payload;
}

Message decodePayload(std::uint32_t msgid, std::span<const std::uint8_t> payload) {
  const detail::Definition* d = detail::definition(msgid);
  if (!d) throw DecodeError("message id " + std::to_string(msgid) + ": not one the link knows");
  if (payload.size() > d->info.max_length) {
    throw DecodeError(std::string(d->info.name) + ": payload of " + std::to_string(payload.size()) +
                      " bytes, at most " + std::to_string(d->info.max_length));
  }
  std::vector<std::uint8_t> full(d->info.max_length, 0);
  std::copy(payload.begin(), payload.end(), full.begin());
  Message message = d->make();
  std::visit(
      [&](auto& m) {
        for (const detail::WireField& w : d->wire)
          d->fields[w.field].get(&m, full.data() + w.offset);
      },
      message);
  return message;
}

std::vector<std::uint8_t> encodeFrame(const Message& message, const FrameHeader& header) {
  Frame frame;
  frame.version = header.version;
  frame.seq = header.seq;
  frame.sysid = header.sysid;
  frame.compid = header.compid;
  frame.msgid = messageId(message);
  if (header.version == 1 && frame.msgid > 0xFF) {
    throw std::invalid_argument(nameOf(frame.msgid) + ": message id " +
                                std::to_string(frame.msgid) +
                                " does not fit a MAVLink 1 frame (ids 0-255)");
  }
  frame.payload = encodePayload(message, header.version);
  return serialise(frame);
}

std::vector<std::uint8_t> serialise(const Frame& frame) {
  const MessageInfo* info = messageInfo(frame.msgid);
  if (!info) {
    throw std::invalid_argument("message id " + std::to_string(frame.msgid) +
                                ": not one the link knows, so no CRC_EXTRA for its checksum");
  }
  const std::string name = info->name;
  if (frame.payload.size() > info->max_length) {
    throw std::invalid_argument(name + ": payload of " + std::to_string(frame.payload.size()) +
                                " bytes, at most " + std::to_string(info->max_length));
  }
  const auto len = static_cast<std::uint8_t>(frame.payload.size());
  std::vector<std::uint8_t> out;
  if (frame.version == 2) {
    if (frame.incompat_flags & ~kIncompatSigned) {
      throw std::invalid_argument(name + ": incompatibility flags " + hex2(frame.incompat_flags) +
                                  ", only 0x01 (signed) is known");
    }
    out = {kMagicV2,  len,         frame.incompat_flags, frame.compat_flags,
           frame.seq, frame.sysid, frame.compid};
    out.resize(10);
    detail::storeLE(frame.msgid, 3, out.data() + 7);
  } else if (frame.version == 1) {
    if (frame.incompat_flags || frame.compat_flags) {
      throw std::invalid_argument(name + ": a MAVLink 1 frame has no flags (nor a signature)");
    }
    out = {kMagicV1,    len,          frame.seq,
           frame.sysid, frame.compid, static_cast<std::uint8_t>(frame.msgid)};
  } else {
    throw std::invalid_argument(name + ": MAVLink version " + std::to_string(frame.version) +
                                ", expected 1 or 2");
  }
  out.insert(out.end(), frame.payload.begin(), frame.payload.end());
  // The checksum covers everything after the start byte, then the message's CRC_EXTRA.
  const std::uint16_t crc =
      crcAccumulate(info->crc_extra, crc16(std::span<const std::uint8_t>(out).subspan(1)));
  out.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  out.push_back(static_cast<std::uint8_t>(crc >> 8));
  if (frame.is_signed()) {
    if (frame.timestamp >> 48) {
      throw std::invalid_argument(name + ": signing timestamp " + std::to_string(frame.timestamp) +
                                  " does not fit 48 bits");
    }
    out.push_back(frame.link_id);
    out.resize(out.size() + 6);
    detail::storeLE(frame.timestamp, 6, out.data() + out.size() - 6);
    out.insert(out.end(), frame.signature.begin(), frame.signature.end());
  }
  return out;
}

}  // namespace gpa::mavlink
