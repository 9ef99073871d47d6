// The MAVLink codec (hardware/mavlink): CRC-16/MCRF4XX against its check value; each message's
// CRC_EXTRA and payload lengths, derived from its definition, against the values of the MAVLink
// definitions; the wire order; two frames node-mavlink wrote (an unsigned HEARTBEAT and a signed
// STATUSTEXT) byte for byte; every message through encode, parse and decode in v2 and v1;
// truncation, extensions, STATUSTEXT's text; signing and replay protection; and the stream parser
// against structured and random garbage (seeded), truncation at every length, every single-byte
// corruption and wrong length bytes. node-mavlink checks the codec both ways in the oracle test
// tests/oracle/mavlink.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <optional>
#include <random>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hardware/mavlink/codec.hpp"
#include "hardware/mavlink/messages.hpp"
#include "hardware/mavlink/signing.hpp"
#include "hardware/mavlink/stream_parser.hpp"
#include "tests/common/hex.hpp"

namespace {

using namespace gpa::mavlink;
using Bytes = std::vector<std::uint8_t>;

template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};

Bytes fromHex(std::string_view hex) {
  Bytes out;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2)
    out.push_back(static_cast<std::uint8_t>(std::stoi(std::string(hex.substr(i, 2)), nullptr, 16)));
  return out;
}

using gpa::test::toHex;

std::string nameOf(const Message& m) { return messageName(messageId(m)); }

// One message of each type, every field non-zero (negative numbers, fractions, arrays, the
// extension fields, a text).
std::vector<Message> samples() {
  Odometry odo{.time_usec = 0x0123456789ABCDEFull,
               .frame_id = mav::kFrameLocalNed,
               .child_frame_id = 12,
               .x = 12.5f,
               .y = -3.25f,
               .z = -1.5f,
               .q = {0.5f, -0.5f, 0.5f, -0.5f},
               .vx = 0.75f,
               .vy = -0.125f,
               .vz = 0.0625f,
               .rollspeed = 0.01f,
               .pitchspeed = -0.02f,
               .yawspeed = 0.3f,
               .reset_counter = 3,
               .estimator_type = 6,
               .quality = -1};
  for (int i = 0; i < 21; ++i) {
    odo.pose_covariance[i] = 0.5f * static_cast<float>(i) - 3.0f;
    odo.velocity_covariance[i] = -0.125f * static_cast<float>(i + 1);
  }
  RcChannels rc{.time_boot_ms = 5555, .chancount = 16, .rssi = 200};
  for (int i = 0; i < 18; ++i)
    rc.chan[i] = static_cast<std::uint16_t>(i < 16 ? 1000 + 50 * i : 0xFFFF);
  return {
      Heartbeat{mav::kTypeQuadrotor, mav::kAutopilotPx4, 0x81, 0x06040000, mav::kStateActive, 3},
      SysStatus{0x1020304F, 0x0FEDCBA9, 0x80000001, 523, 16234, -1234, -1, 17, 2, 1001, 1002, 1003,
                0xFFFF, 0x11, 0x2200, 0x33000003},
      StatusText{mav::kSeverityWarning, "Preflight Fail: Accel 0 uncalibrated", 513, 2},
      CommandLong{1, 1, mav::kCmdDoSetMode, 3, 1.0f, 6.0f, -0.25f, 1e-3f, -1e6f, 3.14159f, 123.5f},
      CommandAck{mav::kCmdComponentArmDisarm, mav::kResultInProgress, 42, -123456, 255, 190},
      SetPositionTargetLocalNed{123456789, 1, 1, mav::kFrameLocalNed, 0x0A00, 1.5f, -2.25f, -3.0f,
                                0.5f, -0.75f, 0.125f, 0.01f, -0.02f, 9.81f, 1.5707964f, -0.3f},
      PositionTargetLocalNed{123456790, mav::kFrameLocalNed, 0x0DF8, 1.25f, -2.5f, -3.5f, 0.25f,
                             -0.5f, 0.375f, 0.02f, -0.04f, 0.5f, -1.5707964f, 0.6f},
      LocalPositionNed{987654, 10.5f, -20.25f, -3.75f, 0.1f, -0.2f, 0.3f},
      AttitudeQuaternion{
          4242, 0.5f, -0.5f, 0.5f, -0.5f, 0.01f, -0.02f, 0.5f, {1.0f, 0.25f, -0.25f, 0.5f}},
      odo,
      rc,
      ExtendedSysState{3, mav::kLandedStateInAir},
  };
}

// What a v1 frame carries of a message: its base fields, the extensions zero.
Message baseFieldsOnly(Message m) {
  std::visit(
      Overloaded{[](SysStatus& s) {
                   s.onboard_control_sensors_present_extended = 0;
                   s.onboard_control_sensors_enabled_extended = 0;
                   s.onboard_control_sensors_health_extended = 0;
                 },
                 [](StatusText& s) { s.id = 0, s.chunk_seq = 0; },
                 [](CommandAck& s) {
                   s.progress = 0, s.result_param2 = 0;
                   s.target_system = 0, s.target_component = 0;
                 },
                 [](AttitudeQuaternion& s) { s.repr_offset_q = {}; },
                 [](Odometry& s) { s.reset_counter = 0, s.estimator_type = 0, s.quality = 0; },
                 [](auto&) {}},
      m);
  return m;
}

struct Parsed {
  std::vector<Frame> frames;
  ParserCounters counters;
};

Parsed parseAll(std::span<const std::uint8_t> stream) {
  StreamParser parser;
  parser.feed(stream);
  Parsed p;
  while (auto f = parser.next()) p.frames.push_back(*f);
  p.counters = parser.counters();
  return p;
}

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const Bytes& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// A v2 frame laid out as the specification says, whatever its flags, id, payload and CRC_EXTRA:
// for the frames serialise() refuses to write.
Bytes rawV2(std::uint8_t incompat, std::uint32_t msgid, const Bytes& payload,
            std::uint8_t crc_extra, std::uint8_t seq = 0) {
  Bytes b(10 + payload.size() + 2);
  const std::uint8_t header[10] = {0xFD,
                                   static_cast<std::uint8_t>(payload.size()),
                                   incompat,
                                   0,
                                   seq,
                                   1,
                                   1,
                                   static_cast<std::uint8_t>(msgid),
                                   static_cast<std::uint8_t>(msgid >> 8),
                                   static_cast<std::uint8_t>(msgid >> 16)};
  std::copy(std::begin(header), std::end(header), b.begin());
  std::copy(payload.begin(), payload.end(), b.begin() + 10);
  b.resize(10 + payload.size());
  const std::uint16_t crc = crcAccumulate(crc_extra, crc16(std::span(b).subspan(1)));
  b.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  b.push_back(static_cast<std::uint8_t>(crc >> 8));
  return b;
}

bool isStart(std::uint8_t b) { return b == kMagicV1 || b == kMagicV2; }

// node-mavlink 2.3.0 wrote these (tests/oracle/mavlink): a HEARTBEAT from sysid 255, compid 190,
// seq 0 (type GCS, autopilot invalid, base_mode 0, custom_mode 0, system_status active, version 3)
// and a STATUSTEXT signed with the passphrase "gpa console" on link 3 at 2025-06-01 12:00:00.250
// UTC (sysid 1, compid 1, seq 42; severity warning, "gpa signing vector", id 7, chunk_seq 0).
const char* const kNodeHeartbeat = "fd09000000ffbe0000000000000006080004033d48";
const char* const kNodeSignedStatusText =
    "fd3401002a0101fd000004677061207369676e696e6720766563746f72000000000000000000000000000000000000"
    "000000000000000000000000000007d8d003a8992059e51dff07e0fdfc42";
constexpr std::uint64_t kNodeSigningUnixMs = 1748779200250;

// ------------------------------------------------------------------------------------------------

TEST(MavlinkCrc, CheckValueOfCrc16Mcrf4xx) {
  const std::string_view check = "123456789";
  const Bytes bytes(check.begin(), check.end());
  EXPECT_EQ(crc16(bytes), 0x6F91);
  std::uint16_t crc = 0xFFFF;
  for (std::uint8_t b : bytes) crc = crcAccumulate(b, crc);
  EXPECT_EQ(crc, 0x6F91);
  EXPECT_EQ(crc16({}), 0xFFFF);
}

TEST(MavlinkMessages, CrcExtraAndLengthsAreThoseOfTheMavlinkDefinitions) {
  struct Known {
    std::uint32_t id;
    const char* name;
    int crc_extra, min_length, max_length;
  };
  // From the MAVLink definitions (common.xml, minimal.xml), not from our code.
  const Known known[] = {
      {0, "HEARTBEAT", 50, 9, 9},
      {1, "SYS_STATUS", 124, 31, 43},
      {253, "STATUSTEXT", 83, 51, 54},
      {76, "COMMAND_LONG", 152, 33, 33},
      {77, "COMMAND_ACK", 143, 3, 10},
      {84, "SET_POSITION_TARGET_LOCAL_NED", 143, 53, 53},
      {85, "POSITION_TARGET_LOCAL_NED", 140, 51, 51},
      {32, "LOCAL_POSITION_NED", 185, 28, 28},
      {31, "ATTITUDE_QUATERNION", 246, 32, 48},
      {331, "ODOMETRY", 91, 230, 233},
      {65, "RC_CHANNELS", 118, 42, 42},
      {245, "EXTENDED_SYS_STATE", 130, 2, 2},
  };
  std::set<std::uint32_t> ids;
  for (const Message& m : samples()) ids.insert(messageId(m));
  EXPECT_EQ(ids.size(), std::size(known));
  for (const Known& k : known) {
    SCOPED_TRACE(k.name);
    EXPECT_TRUE(ids.count(k.id));
    const MessageInfo* info = messageInfo(k.id);
    ASSERT_NE(info, nullptr);
    EXPECT_EQ(info->id, k.id);
    EXPECT_STREQ(info->name, k.name);
    EXPECT_STREQ(messageName(k.id), k.name);
    EXPECT_EQ(info->crc_extra, k.crc_extra);
    EXPECT_EQ(info->min_length, k.min_length);
    EXPECT_EQ(info->max_length, k.max_length);
  }
  EXPECT_EQ(messageInfo(9999), nullptr);
  EXPECT_EQ(messageName(2), nullptr);
  EXPECT_EQ(Heartbeat::kId, 0u);
  EXPECT_STREQ(Odometry::kName, "ODOMETRY");
}

TEST(MavlinkCodec, WireOrderSortsBaseFieldsBySizeAndAppendsExtensionsInXmlOrder) {
  // COMMAND_LONG: the XML lists target_system, target_component, command, confirmation, param1..7;
  // on the wire the floats come first, then command, then the bytes in XML order.
  const Bytes p = encodePayload(CommandLong{0x11, 0x22, 0x3344, 0x55, 1, 2, 3, 4, 5, 6, 7});
  ASSERT_EQ(p.size(), 33u);
  EXPECT_EQ(toHex(std::span(p).first(4)), "0000803f");        // param1 = 1.0f, little-endian
  EXPECT_EQ(toHex(std::span(p).subspan(24, 4)), "0000e040");  // param7 = 7.0f
  EXPECT_EQ(toHex(std::span(p).subspan(28)), "4433112255");
  // COMMAND_ACK: extensions after the base fields, in XML order, not sorted (the int32 after a
  // byte).
  const Bytes a = encodePayload(CommandAck{0x0190, 0x05, 0x2A, -2, 0x0B, 0x0C});
  EXPECT_EQ(toHex(a), "9001052afeffffff0b0c");
  // SYS_STATUS: battery_remaining, the one int8_t, last of the base fields (offset 30).
  SysStatus s;
  s.battery_remaining = -7;
  s.onboard_control_sensors_health_extended = 0x01020304;
  const Bytes b = encodePayload(s);
  ASSERT_EQ(b.size(), 43u);
  EXPECT_EQ(b[30], 0xF9);
  EXPECT_EQ(toHex(std::span(b).subspan(39)), "04030201");
  // RC_CHANNELS: time_boot_ms, chan1_raw..chan18_raw, then chancount and rssi.
  RcChannels rc{.time_boot_ms = 1, .chancount = 18, .rssi = 99};
  rc.chan[0] = 0x0102;
  rc.chan[17] = 0x0304;
  const Bytes r = encodePayload(rc);
  ASSERT_EQ(r.size(), 42u);
  EXPECT_EQ(toHex(std::span(r).subspan(4, 2)), "0201");
  EXPECT_EQ(toHex(std::span(r).subspan(38)), "04031263");
}

TEST(MavlinkCodec, HeartbeatFrameIsTheBytesNodeMavlinkWrites) {
  const Heartbeat hb{mav::kTypeGcs, mav::kAutopilotInvalid, 0, 0, mav::kStateActive, 3};
  const Bytes bytes = encodeFrame(hb, {.seq = 0, .sysid = 255, .compid = 190, .version = 2});
  EXPECT_EQ(toHex(bytes), kNodeHeartbeat);
  const Parsed p = parseAll(fromHex(kNodeHeartbeat));
  ASSERT_EQ(p.frames.size(), 1u);
  const Frame& f = p.frames[0];
  EXPECT_EQ(f.version, 2);
  EXPECT_EQ(f.sysid, 255);
  EXPECT_EQ(f.compid, 190);
  EXPECT_EQ(f.msgid, 0u);
  EXPECT_EQ(f.checksum, 0x483D);
  EXPECT_EQ(decodePayload(f.msgid, f.payload), Message{hb});
}

TEST(MavlinkCodec, EveryMessageRoundTripsInV2AndV1) {
  std::uint8_t seq = 0;
  for (const Message& m : samples()) {
    for (int version : {2, 1}) {
      if (version == 1 && messageId(m) > 255) continue;
      SCOPED_TRACE(nameOf(m) + " v" + std::to_string(version));
      const FrameHeader header{.seq = ++seq, .sysid = 7, .compid = 191, .version = version};
      const Bytes bytes = encodeFrame(m, header);
      const MessageInfo& info = *messageInfo(messageId(m));
      // Every sample's last field on the wire is non-zero: nothing truncated.
      EXPECT_EQ(bytes.size(),
                (version == 2 ? 12u : 8u) + (version == 2 ? info.max_length : info.min_length));
      const Parsed p = parseAll(bytes);
      ASSERT_EQ(p.frames.size(), 1u);
      const Frame& f = p.frames[0];
      EXPECT_EQ(f.version, version);
      EXPECT_EQ(f.seq, header.seq);
      EXPECT_EQ(f.sysid, 7);
      EXPECT_EQ(f.compid, 191);
      EXPECT_EQ(f.msgid, messageId(m));
      EXPECT_FALSE(f.is_signed());
      EXPECT_EQ(decodePayload(f.msgid, f.payload), version == 2 ? m : baseFieldsOnly(m));
      EXPECT_EQ(serialise(f), bytes);
      EXPECT_EQ(p.counters.frames, 1u);
      EXPECT_EQ(p.counters.bytes_skipped + p.counters.bad_checksum + p.counters.bad_length +
                    p.counters.bad_flags + p.counters.unknown_message,
                0u);
    }
  }
}

TEST(MavlinkCodec, TrailingZerosAreTruncatedInV2NeverBelowOneByte) {
  // COMMAND_ACK without its extensions: the base fields alone.
  const CommandAck ack{mav::kCmdNavLand, mav::kResultFailed};
  EXPECT_EQ(toHex(encodePayload(ack)), "150004");
  // ATTITUDE_QUATERNION whose last base field and extension are zero: cut after pitchspeed.
  AttitudeQuaternion att{7, 1, 0, 0, 0, 0.5f, -0.25f, 0, {}};
  const Bytes a = encodePayload(att);
  EXPECT_EQ(a.size(), 28u);
  EXPECT_EQ(decodePayload(AttitudeQuaternion::kId, a), Message{att});
  // Zeros inside a field count too: the high bytes of the last non-zero field are cut.
  const Heartbeat hb{0, 0, 0, 0x00000102, 0, 0};
  EXPECT_EQ(toHex(encodePayload(hb)), "0201");
  EXPECT_EQ(decodePayload(Heartbeat::kId, fromHex("0201")), Message{hb});
  // All zero: one byte stays.
  const ExtendedSysState zero{};
  EXPECT_EQ(toHex(encodePayload(zero)), "00");
  const Bytes frame = encodeFrame(zero, {});
  EXPECT_EQ(frame[1], 1);
  EXPECT_EQ(decodePayload(ExtendedSysState::kId, parseAll(frame).frames.at(0).payload),
            Message{zero});
  // A sender that cuts the last byte too (node-mavlink does): decoded as all zero.
  EXPECT_EQ(decodePayload(ExtendedSysState::kId, Bytes{}), Message{zero});
  // v1 never truncates: the base fields whole, zeros and all.
  EXPECT_EQ(encodePayload(att, 1).size(), 32u);
  EXPECT_EQ(encodePayload(zero, 1).size(), 2u);
  EXPECT_EQ(encodeFrame(Heartbeat{}, {.version = 1}).size(), 6u + 9u + 2u);
}

TEST(MavlinkCodec, ExtensionsAreDroppedInV1AndReadWhenAV1PayloadCarriesThem) {
  const CommandAck ack{mav::kCmdComponentArmDisarm, mav::kResultInProgress, 42, -123456, 255, 190};
  const Bytes v1 = encodePayload(ack, 1);
  EXPECT_EQ(toHex(v1), "900105");
  EXPECT_EQ(decodePayload(CommandAck::kId, v1),
            (Message{CommandAck{mav::kCmdComponentArmDisarm, mav::kResultInProgress}}));
  // A v1 frame with the extensions in it (node-mavlink writes them): read whole.
  Frame f;
  f.version = 1;
  f.msgid = CommandAck::kId;
  f.payload = encodePayload(ack, 2);
  const Parsed p = parseAll(serialise(f));
  ASSERT_EQ(p.frames.size(), 1u);
  EXPECT_EQ(decodePayload(CommandAck::kId, p.frames[0].payload), Message{ack});
}

TEST(MavlinkCodec, StatusTextOfFiftyCharactersHasNoNul) {
  const std::string fifty = "0123456789abcdefghijABCDEFGHIJ0123456789klmnopqrst";
  ASSERT_EQ(fifty.size(), 50u);
  const StatusText full{mav::kSeverityCritical, fifty, 0, 0};
  const Bytes p = encodePayload(full);
  ASSERT_EQ(p.size(), 51u);  // the extensions zero: cut; no NUL after the text
  EXPECT_EQ(std::string(p.begin() + 1, p.end()), fifty);
  EXPECT_EQ(decodePayload(StatusText::kId, p), Message{full});
  const StatusText with_id{mav::kSeverityCritical, fifty, 300, 1};
  EXPECT_EQ(decodePayload(StatusText::kId, encodePayload(with_id)), Message{with_id});
  // Shorter: NUL-padded (and the padding truncated in v2).
  const StatusText hello{mav::kSeverityInfo, "hello", 0, 0};
  EXPECT_EQ(toHex(encodePayload(hello)), "0668656c6c6f");
  const Bytes v1 = encodePayload(hello, 1);
  ASSERT_EQ(v1.size(), 51u);
  EXPECT_EQ(v1[6], 0);
  EXPECT_EQ(v1[50], 0);
  EXPECT_EQ(decodePayload(StatusText::kId, v1), Message{hello});
  const StatusText empty{mav::kSeverityInfo, "", 5, 0};
  EXPECT_EQ(decodePayload(StatusText::kId, encodePayload(empty)), Message{empty});
}

TEST(MavlinkCodec, ErrorsNameTheMessageAndTheFault) {
  const auto error = [](auto&& f) -> std::string {
    try {
      f();
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error([] { decodePayload(CommandAck::kId, Bytes(12, 1)); }),
            "COMMAND_ACK: payload of 12 bytes, at most 10");
  EXPECT_EQ(error([] { decodePayload(9999, Bytes(3, 1)); }),
            "message id 9999: not one the link knows");
  EXPECT_THROW(decodePayload(9999, Bytes{}), DecodeError);
  EXPECT_EQ(error([] {
              encodePayload(StatusText{6, std::string(51, 'x')});
            }),
            "STATUSTEXT.text: text of 51 characters, at most 50");
  EXPECT_EQ(error([] { encodeFrame(Odometry{}, {.version = 1}); }),
            "ODOMETRY: message id 331 does not fit a MAVLink 1 frame (ids 0-255)");
  EXPECT_EQ(error([] { encodePayload(Heartbeat{}, 3); }),
            "HEARTBEAT: MAVLink version 3, expected 1 or 2");
  Frame f;
  f.msgid = 9999;
  EXPECT_EQ(error([&] { serialise(f); }),
            "message id 9999: not one the link knows, so no CRC_EXTRA for its checksum");
  f.msgid = Heartbeat::kId;
  f.incompat_flags = 0x02;
  EXPECT_EQ(error([&] { serialise(f); }),
            "HEARTBEAT: incompatibility flags 0x02, only 0x01 (signed) is known");
  f.incompat_flags = 0;
  f.payload.assign(10, 1);
  EXPECT_EQ(error([&] { serialise(f); }), "HEARTBEAT: payload of 10 bytes, at most 9");
}

// ------------------------------------------------------------------------------------------------

TEST(MavlinkSigning, KeysAndTimestamps) {
  EXPECT_EQ(toHex(keyFromPassphrase("abc")),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");  // FIPS 180-2
  EXPECT_EQ(keyFromPassphrase("gpa console"),
            keyFromHex("577BE2917E645704B942D2DD0B557C49DA78D3F5D4D5959B681D55C6781F6B77"));
  const auto error = [](std::string_view hex) -> std::string {
    try {
      keyFromHex(hex);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(no error)";
  };
  EXPECT_EQ(error("abcd"), "signing key: 4 characters, expected 64 hexadecimal digits");
  EXPECT_EQ(error(std::string(63, '0') + "g"),
            "signing key: 'g' at position 63 is not a hexadecimal digit");
  constexpr std::uint64_t k2015 = 1'420'070'400ull * 1'000'000'000ull;
  EXPECT_EQ(signingTimestamp(k2015), 0u);
  EXPECT_EQ(signingTimestamp(k2015 + 1'000'000'000ull), 100'000u);  // 10 us units
  EXPECT_EQ(signingTimestamp(k2015 + 19'999), 1u);
  EXPECT_EQ(signingTimestamp(0), 0u);
  EXPECT_EQ(signingTimestamp(kNodeSigningUnixMs * 1'000'000ull),
            (kNodeSigningUnixMs - 1'420'070'400'000ull) * 100);
}

TEST(MavlinkSigning, SignedFrameIsTheBytesNodeMavlinkWrites) {
  Signer signer(keyFromPassphrase("gpa console"), 3);
  const StatusText text{mav::kSeverityWarning, "gpa signing vector", 7, 0};
  const Bytes bytes =
      signer.encode(text, {.seq = 42, .sysid = 1, .compid = 1}, kNodeSigningUnixMs * 1'000'000ull);
  EXPECT_EQ(toHex(bytes), kNodeSignedStatusText);
  const Parsed p = parseAll(fromHex(kNodeSignedStatusText));
  ASSERT_EQ(p.frames.size(), 1u);
  const Frame& f = p.frames[0];
  EXPECT_TRUE(f.is_signed());
  EXPECT_EQ(f.link_id, 3);
  EXPECT_EQ(f.timestamp, signingTimestamp(kNodeSigningUnixMs * 1'000'000ull));
  EXPECT_EQ(toHex(f.signature), "ff07e0fdfc42");
  EXPECT_EQ(decodePayload(f.msgid, f.payload), Message{text});
  SignatureVerifier verifier(keyFromPassphrase("gpa console"), true);
  EXPECT_EQ(verifier.verify(f), "");
}

TEST(MavlinkSigning, AlteredFramesAndWrongKeysFail) {
  const SigningKey key = keyFromPassphrase("correct horse");
  Signer signer(key, 1);
  const Bytes good = signer.encode(samples()[3], {.seq = 9, .sysid = 2, .compid = 3},
                                   1'800'000'000'000'000'000ull);
  ASSERT_EQ(good.size(), 12u + 33u + 13u);
  EXPECT_EQ(good[2], kIncompatSigned);
  const Frame frame = parseAll(good).frames.at(0);
  EXPECT_EQ(SignatureVerifier(key, true).verify(frame), "");
  EXPECT_EQ(SignatureVerifier(keyFromPassphrase("correct horsf"), false).verify(frame),
            "bad signature: a wrong key or an altered frame");
  // Every field the signature covers, altered (the checksum made right again, as an attacker
  // would): refused. The checksum does not cover the signature block, so the parser hands these
  // frames out and the verifier must refuse them.
  const std::vector<std::function<void(Frame&)>> alterations = {
      [](Frame& f) { f.payload[5] ^= 0x01; },   [](Frame& f) { f.seq ^= 0x80; },
      [](Frame& f) { f.sysid ^= 0x01; },        [](Frame& f) { f.compid ^= 0x10; },
      [](Frame& f) { f.compat_flags ^= 0x01; }, [](Frame& f) { f.link_id ^= 0x02; },
      [](Frame& f) { f.timestamp ^= 0x1; },     [](Frame& f) { f.signature[0] ^= 0x40; },
      [](Frame& f) { f.signature[5] ^= 0x01; },
  };
  for (std::size_t i = 0; i < alterations.size(); ++i) {
    SCOPED_TRACE("alteration " + std::to_string(i));
    Frame altered = frame;
    alterations[i](altered);
    const Parsed p = parseAll(serialise(altered));
    ASSERT_EQ(p.frames.size(), 1u);
    EXPECT_EQ(SignatureVerifier(key, true).verify(p.frames[0]),
              "bad signature: a wrong key or an altered frame");
  }
  // Any flipped bit of the payload without the checksum made right: the parser refuses it.
  Bytes flipped = good;
  flipped[12] ^= 0x04;
  EXPECT_EQ(parseAll(flipped).counters.bad_checksum, 1u);
  EXPECT_THROW(signer.encode(Heartbeat{}, {.version = 1}, 0), std::invalid_argument);
}

TEST(MavlinkSigning, ReplaysAndOldTimestampsAreRefusedPerStream) {
  const SigningKey key = keyFromPassphrase("replay");
  constexpr std::uint64_t t0 = 1'750'000'000'000'000'000ull;  // ns since the Unix epoch
  Signer signer(key, 0);
  const auto frameOf = [](const Bytes& b) { return parseAll(b).frames.at(0); };
  const Frame a = frameOf(signer.encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0));
  // The signer's timestamps strictly increase, whatever the clock says.
  const Frame b = frameOf(signer.encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0));
  EXPECT_EQ(b.timestamp, a.timestamp + 1);
  const Frame older =
      frameOf(Signer(key, 0).encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0 - 1'000'000'000ull));
  SignatureVerifier verifier(key, true);
  EXPECT_EQ(verifier.verify(a), "");
  EXPECT_EQ(verifier.verify(a), "replayed or old timestamp " + std::to_string(a.timestamp) +
                                    " on stream (sysid 1, compid 1, link 0), last accepted " +
                                    std::to_string(a.timestamp));
  EXPECT_EQ(verifier.verify(b), "");
  EXPECT_NE(verifier.verify(older), "");
  EXPECT_NE(verifier.verify(a), "");
  // Another stream (link 1, or another component) has its own last timestamp: one second older is
  // accepted there; more than a minute older than the newest seen is refused for a new stream.
  const Frame other_link =
      frameOf(Signer(key, 1).encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0 - 1'000'000'000ull));
  EXPECT_EQ(verifier.verify(other_link), "");
  const Frame stale = frameOf(
      Signer(key, 2).encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0 - 61'000'000'000ull));
  EXPECT_NE(verifier.verify(stale).find("more than a minute older"), std::string::npos);
  const Frame other_component = frameOf(
      Signer(key, 0).encode(Heartbeat{}, {.sysid = 1, .compid = 2}, t0 - 59'000'000'000ull));
  EXPECT_EQ(verifier.verify(other_component), "");
  // A refused frame changes nothing: the next one of its stream is still accepted.
  const Frame c = frameOf(signer.encode(Heartbeat{}, {.sysid = 1, .compid = 1}, t0 + 10));
  EXPECT_EQ(verifier.verify(c), "");
}

TEST(MavlinkSigning, UnsignedFramesAreRefusedOnlyWhenSigningIsRequired) {
  const SigningKey key = keyFromPassphrase("k");
  const Frame unsigned_frame = parseAll(encodeFrame(Heartbeat{}, {})).frames.at(0);
  EXPECT_EQ(SignatureVerifier(key, false).verify(unsigned_frame), "");
  EXPECT_EQ(SignatureVerifier(key, true).verify(unsigned_frame),
            "unsigned frame refused: signing is required");
  const Frame v1 = parseAll(encodeFrame(Heartbeat{}, {.version = 1})).frames.at(0);
  EXPECT_EQ(SignatureVerifier(key, false).verify(v1), "");
  EXPECT_NE(SignatureVerifier(key, true).verify(v1), "");
  // A wrong signature is refused even when signing is optional.
  Signer signer(keyFromPassphrase("other"), 0);
  const Frame foreign =
      parseAll(signer.encode(Heartbeat{}, {}, 1'750'000'000'000'000'000ull)).frames.at(0);
  EXPECT_NE(SignatureVerifier(key, false).verify(foreign), "");
}

// ------------------------------------------------------------------------------------------------

// A byte that is not a start byte (0xFD, 0xFE).
std::uint8_t nonStart(std::mt19937& rng) {
  const int v = std::uniform_int_distribution<int>(0, 253)(rng);
  return static_cast<std::uint8_t>(v >= 0xFD ? 0xFF : v);
}

// One valid frame of a random sample, version, header and signing.
Bytes randomValidFrame(std::mt19937& rng, Signer& signer, std::uint64_t& clock_ns) {
  const std::vector<Message> all = samples();
  const Message& m = all[std::uniform_int_distribution<std::size_t>(0, all.size() - 1)(rng)];
  const auto byte = [&] { return static_cast<std::uint8_t>(rng()); };
  FrameHeader h{.seq = byte(), .sysid = byte(), .compid = byte(), .version = 2};
  if (messageId(m) <= 255 && rng() % 2) h.version = 1;
  if (h.version == 2 && rng() % 4 == 0) return signer.encode(m, h, clock_ns += 1'000'000);
  return encodeFrame(m, h);
}

// Frames of make(seq) for seq = 1, 2, ... of which only those without a start byte after their
// first are kept, until they are `bytes` long together: frames whose interior a parser that is out
// of step cannot mistake for a start.
std::vector<Bytes> cleanCopies(const std::function<Bytes(std::uint8_t)>& make, std::size_t bytes) {
  std::vector<Bytes> out;
  std::size_t total = 0;
  for (int seq = 1; total < bytes && seq < 256; ++seq) {
    Bytes b = make(static_cast<std::uint8_t>(seq));
    if (std::any_of(b.begin() + 1, b.end(), isStart)) continue;
    total += b.size();
    out.push_back(std::move(b));
  }
  EXPECT_GE(total, bytes) << "too few clean copies";
  return out;
}

// Copies of the HEARTBEAT node-mavlink wrote, with other sequence numbers.
std::vector<Bytes> cleanHeartbeats(std::size_t bytes) {
  return cleanCopies(
      [](std::uint8_t seq) {
        return encodeFrame(
            Heartbeat{mav::kTypeGcs, mav::kAutopilotInvalid, 0, 0, mav::kStateActive, 3},
            {.seq = seq, .sysid = 255, .compid = 190});
      },
      bytes);
}

// The longest a parser out of step can be held by one false start: a whole frame, 280 bytes.
constexpr std::size_t kLongestFrame = 10 + 255 + 2 + 13;

// `prefix` (a frame cut short, a corrupted one) followed by clean frames `sent`: whatever a
// verifier accepts of the stream is among `sent`, in order (never the prefix, never another
// frame), and every frame of `sent` that starts a whole frame's length after the prefix's end is
// accepted: a false start can only lie in the prefix, and it holds the parser at most that long.
void expectOnlySentFramesAndInStep(const Bytes& prefix, const std::vector<Bytes>& sent,
                                   std::optional<SigningKey> key) {
  Bytes stream = prefix;
  std::vector<std::size_t> offsets;
  for (const Bytes& b : sent) {
    offsets.push_back(stream.size());
    stream.insert(stream.end(), b.begin(), b.end());
  }
  ASSERT_GE(offsets.back(), prefix.size() + kLongestFrame) << "too few frames after the prefix";
  std::optional<SignatureVerifier> verifier;
  if (key) verifier.emplace(*key, false);
  std::vector<bool> accepted(sent.size(), false);
  std::size_t next = 0;
  for (const Frame& f : parseAll(stream).frames) {
    if (verifier && verifier->verify(f) != "") continue;
    const Bytes bytes = serialise(f);
    while (next < sent.size() && sent[next] != bytes) ++next;
    ASSERT_LT(next, sent.size()) << "accepted a frame that was not sent: " << toHex(bytes);
    accepted[next++] = true;
  }
  for (std::size_t i = 0; i < sent.size(); ++i) {
    if (offsets[i] >= prefix.size() + kLongestFrame) {
      ASSERT_TRUE(accepted[i]) << "frame " << i << " of " << sent.size()
                               << " not decoded: the parser is out of step";
    }
  }
}

TEST(MavlinkParser, StructuredGarbageBetweenFramesIsAccountedForExactly) {
  // Garbage of non-start bytes and self-contained decoys: frames refused for their flags, their
  // length or their checksum, and well-formed frames of unknown ids. Every byte of a decoy but its
  // first is a non-start byte, so after each refusal the parser must find the next frame.
  std::mt19937 rng(20240611);
  std::vector<const MessageInfo*> known;  // ids whose bytes hold no start byte
  for (const Message& m : samples())
    if (messageId(m) != StatusText::kId) known.push_back(messageInfo(messageId(m)));
  Signer signer(keyFromPassphrase("fuzz"), 5);
  std::uint64_t clock_ns = 1'750'000'000'000'000'000ull;
  Bytes stream;
  std::vector<Bytes> valid;
  ParserCounters expected;
  std::uint64_t unknown_bytes = 0;
  const auto garbage = [&](int max) {
    for (int n = std::uniform_int_distribution<int>(0, max)(rng); n > 0; --n)
      stream.push_back(nonStart(rng));
  };
  const auto header = [&](bool v2, std::uint8_t len, std::uint32_t msgid, std::uint8_t incompat) {
    Bytes h{v2 ? kMagicV2 : kMagicV1, len};
    if (v2) h.insert(h.end(), {incompat, nonStart(rng)});
    h.insert(h.end(), {nonStart(rng), nonStart(rng), nonStart(rng)});
    h.push_back(static_cast<std::uint8_t>(msgid));
    if (v2)
      h.insert(h.end(),
               {static_cast<std::uint8_t>(msgid >> 8), static_cast<std::uint8_t>(msgid >> 16)});
    return h;
  };
  for (int round = 0; round < 200; ++round) {
    garbage(12);
    for (int d = std::uniform_int_distribution<int>(0, 3)(rng); d > 0; --d) {
      const int kind = std::uniform_int_distribution<int>(0, 3)(rng);
      const MessageInfo& info =
          *known[std::uniform_int_distribution<std::size_t>(0, known.size() - 1)(rng)];
      const bool v2 = info.id > 255 || kind == 0 || rng() % 2;
      const std::uint8_t signed_flag = v2 && rng() % 3 == 0 ? kIncompatSigned : 0;
      Bytes decoy;
      if (kind == 0) {  // an incompatibility flag we do not know
        std::uint8_t flags;
        do flags = nonStart(rng);
        while ((flags & ~kIncompatSigned) == 0);
        decoy = {kMagicV2, nonStart(rng), flags, nonStart(rng)};
        ++expected.bad_flags;
      } else if (kind == 1) {  // longer than the message's definition
        const auto len = static_cast<std::uint8_t>(
            std::uniform_int_distribution<int>(info.max_length + 1, 0xFC)(rng));
        decoy = header(v2, len, info.id, signed_flag);
        ++expected.bad_length;
      } else if (kind == 2) {  // a wrong checksum
        const auto len =
            static_cast<std::uint8_t>(std::uniform_int_distribution<int>(0, info.max_length)(rng));
        decoy = header(v2, len, info.id, signed_flag);
        for (int i = 0; i < len; ++i) decoy.push_back(nonStart(rng));
        const std::uint16_t right =
            crcAccumulate(info.crc_extra, crc16(std::span(decoy).subspan(1)));
        std::uint16_t wrong;
        do
          wrong = static_cast<std::uint16_t>(right ^
                                             std::uniform_int_distribution<int>(1, 0xFFFF)(rng));
        while (isStart(wrong & 0xFF) || isStart(wrong >> 8));
        decoy.insert(decoy.end(), {static_cast<std::uint8_t>(wrong & 0xFF),
                                   static_cast<std::uint8_t>(wrong >> 8)});
        for (std::size_t i = 0; i < (signed_flag ? kSignatureLength : 0); ++i)
          decoy.push_back(nonStart(rng));
        ++expected.bad_checksum;
      } else {  // an id we do not know: skipped whole
        std::uint32_t id;
        do {
          id = v2 ? static_cast<std::uint32_t>(rng() & 0xFFFFFF) : nonStart(rng);
        } while (messageInfo(id) || isStart(id & 0xFF) || isStart((id >> 8) & 0xFF) ||
                 isStart(id >> 16));
        const auto len = nonStart(rng);
        decoy = header(v2, len, id, signed_flag);
        for (std::size_t i = 0; i < len + 2u + (signed_flag ? kSignatureLength : 0); ++i)
          decoy.push_back(nonStart(rng));
        ++expected.unknown_message;
        unknown_bytes += decoy.size();
      }
      stream.insert(stream.end(), decoy.begin(), decoy.end());
      garbage(6);
    }
    valid.push_back(randomValidFrame(rng, signer, clock_ns));
    stream.insert(stream.end(), valid.back().begin(), valid.back().end());
  }
  std::uint64_t valid_bytes = 0;
  for (const Bytes& v : valid) valid_bytes += v.size();
  expected.frames = valid.size();
  // Every other byte is skipped while hunting: garbage, and each refused decoy whole.
  expected.bytes_skipped = stream.size() - valid_bytes - unknown_bytes;

  // Fed in random pieces.
  StreamParser parser;
  std::vector<Frame> frames;
  for (std::size_t at = 0; at < stream.size();) {
    const std::size_t n =
        std::min(stream.size() - at, std::uniform_int_distribution<std::size_t>(1, 64)(rng));
    parser.feed(std::span(stream).subspan(at, n));
    at += n;
    while (auto f = parser.next()) frames.push_back(*f);
  }
  ASSERT_EQ(frames.size(), valid.size());
  for (std::size_t i = 0; i < valid.size(); ++i) {
    ASSERT_EQ(serialise(frames[i]), valid[i]) << "frame " << i;
    EXPECT_NO_THROW(decodePayload(frames[i].msgid, frames[i].payload));
  }
  const ParserCounters& c = parser.counters();
  EXPECT_EQ(c.frames, expected.frames);
  EXPECT_EQ(c.bad_flags, expected.bad_flags);
  EXPECT_EQ(c.bad_length, expected.bad_length);
  EXPECT_EQ(c.bad_checksum, expected.bad_checksum);
  EXPECT_EQ(c.unknown_message, expected.unknown_message);
  EXPECT_EQ(c.bytes_skipped, expected.bytes_skipped);
  EXPECT_GT(
      expected.bad_flags * expected.bad_length * expected.bad_checksum * expected.unknown_message,
      0u);
}

TEST(MavlinkParser, RandomGarbageNeverYieldsAFrameThatWasNotSent) {
  // Garbage of any bytes, start bytes included: a false start of an unknown id is skipped whole
  // and may take a valid frame with it (as in every MAVLink parser), but nothing handed out is
  // other than a frame that was sent, in order, and the parser is in step again afterwards.
  std::mt19937 rng(77);
  Signer signer(keyFromPassphrase("fuzz"), 5);
  std::uint64_t clock_ns = 1'750'000'000'000'000'000ull;
  Bytes stream;
  std::vector<Bytes> valid;
  for (int round = 0; round < 200; ++round) {
    for (int n = std::uniform_int_distribution<int>(0, 48)(rng); n > 0; --n)
      stream.push_back(static_cast<std::uint8_t>(rng()));
    valid.push_back(randomValidFrame(rng, signer, clock_ns));
    stream.insert(stream.end(), valid.back().begin(), valid.back().end());
  }
  const Parsed p = parseAll(stream);
  std::size_t next = 0;
  std::uint64_t decoded_bytes = 0;
  for (const Frame& f : p.frames) {
    const Bytes bytes = serialise(f);
    while (next < valid.size() && valid[next] != bytes) ++next;
    ASSERT_LT(next, valid.size()) << "a frame that was not sent, or out of order: " << toHex(bytes);
    ++next;
    decoded_bytes += bytes.size();
  }
  const ParserCounters& c = p.counters;
  EXPECT_EQ(c.frames, p.frames.size());
  // Frames are lost to skipped unknown ids only; every byte fed is in a frame handed out, skipped
  // while hunting, in a skipped frame of an unknown id (8 to 280 bytes each), or still pending.
  if (p.frames.size() < valid.size()) {
    EXPECT_GT(c.unknown_message, 0u);
  }
  const std::uint64_t rest = stream.size() - decoded_bytes - c.bytes_skipped;
  EXPECT_GE(rest, 8 * c.unknown_message);
  EXPECT_LE(rest, 280 * c.unknown_message + 280);
  EXPECT_GT(p.frames.size(), valid.size() / 2);
  std::printf(
      "random garbage: %zu of %zu frames decoded; %llu skipped bytes, %llu bad checksums, "
      "%llu bad lengths, %llu bad flags, %llu unknown ids\n",
      p.frames.size(), valid.size(), static_cast<unsigned long long>(c.bytes_skipped),
      static_cast<unsigned long long>(c.bad_checksum),
      static_cast<unsigned long long>(c.bad_length), static_cast<unsigned long long>(c.bad_flags),
      static_cast<unsigned long long>(c.unknown_message));
  // In step again: after 600 bytes without a start byte (a pending frame and any false start
  // within it take at most 2 x 280), every frame is decoded.
  StreamParser parser;
  parser.feed(stream);
  const std::vector<Bytes> tail = cleanHeartbeats(60);
  ASSERT_EQ(tail.size(), 3u);
  parser.feed(cat({Bytes(600, 0x00), tail[0], tail[1], tail[2]}));
  std::vector<Bytes> got;
  while (auto f = parser.next()) got.push_back(serialise(*f));
  ASSERT_GE(got.size(), 3u);
  EXPECT_EQ(std::vector<Bytes>(got.end() - 3, got.end()), tail);
}

TEST(MavlinkParser, ATruncatedFrameAtEveryLength) {
  const Bytes frame = fromHex(kNodeHeartbeat);
  ASSERT_TRUE(std::none_of(frame.begin() + 1, frame.end(), isStart));
  const std::vector<Bytes> copies = cleanHeartbeats(kLongestFrame + 60);
  for (std::size_t k = 1; k < frame.size(); ++k) {
    SCOPED_TRACE("cut after " + std::to_string(k) + " bytes");
    const Bytes cut(frame.begin(), frame.begin() + static_cast<std::ptrdiff_t>(k));
    // Alone: nothing yet; the rest arriving later completes it.
    StreamParser parser;
    parser.feed(cut);
    EXPECT_FALSE(parser.next());
    parser.feed(std::span(frame).subspan(k));
    const auto whole = parser.next();
    ASSERT_TRUE(whole);
    EXPECT_EQ(serialise(*whole), frame);
    // Followed by other frames instead. With its header whole (10 bytes), the cut frame fails its
    // checksum and every following frame is found. With a partial header, the header read on into
    // the next frame may be one of an unknown id, skipped whole with what follows, but the parser
    // is in step again within a frame's length.
    if (k >= 10) {
      const Parsed p = parseAll(cat({cut, copies[0], copies[1], copies[2]}));
      ASSERT_EQ(p.frames.size(), 3u);
      for (int i = 0; i < 3; ++i) EXPECT_EQ(serialise(p.frames[i]), copies[i]);
      EXPECT_EQ(p.counters.bad_checksum, 1u);
      EXPECT_EQ(p.counters.bytes_skipped, k);
    } else {
      expectOnlySentFramesAndInStep(cut, copies, std::nullopt);
    }
  }
}

TEST(MavlinkParser, NoSingleByteCorruptionIsAcceptedAsAnotherFrame) {
  // Every byte of a frame replaced by every other value (every 51st for the large ODOMETRY), then
  // clean frames: only those are accepted (the signed ones through the verifier), and the parser is
  // in step within a frame's length (a corrupted byte may become a start byte of an unknown id).
  const SigningKey key = keyFromPassphrase("gpa console");
  struct Case {
    std::string what;
    Bytes frame;
    std::vector<Bytes> next;
    int step;
  };
  const std::size_t after = kLongestFrame + 300;
  Signer signer(key, 3);
  std::uint64_t clock_ns = kNodeSigningUnixMs * 1'000'000ull;
  const std::vector<Case> cases = {
      {"HEARTBEAT v2", fromHex(kNodeHeartbeat), cleanHeartbeats(after), 1},
      {"COMMAND_LONG v1", encodeFrame(samples()[3], {.version = 1}),
       cleanCopies(
           [](std::uint8_t s) { return encodeFrame(samples()[3], {.seq = s, .version = 1}); },
           after),
       1},
      // (Signed HEARTBEATs follow: STATUSTEXT's id, 253, is a start byte itself.)
      {"STATUSTEXT signed", fromHex(kNodeSignedStatusText),
       cleanCopies(
           [&](std::uint8_t s) {
             return signer.encode(samples()[0], {.seq = s, .sysid = 1, .compid = 1},
                                  clock_ns += 10'000);
           },
           after),
       1},
      {"ODOMETRY v2", encodeFrame(samples()[9], {}),
       cleanCopies([](std::uint8_t s) { return encodeFrame(samples()[9], {.seq = s}); }, after),
       51},
  };
  int corruptions = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    for (std::size_t i = 0; i < c.frame.size(); ++i) {
      for (int x = 1; x < 256; x += c.step) {
        SCOPED_TRACE("byte " + std::to_string(i) + " ^ " + std::to_string(x));
        Bytes corrupted = c.frame;
        corrupted[i] ^= static_cast<std::uint8_t>(x);
        expectOnlySentFramesAndInStep(corrupted, c.next, key);
        ++corruptions;
        if (testing::Test::HasFailure()) return;
      }
    }
  }
  EXPECT_EQ(corruptions, (21 + 41 + 77) * 255 + 245 * 5);
}

TEST(MavlinkParser, WrongLengthBytes) {
  const Bytes frame = fromHex(kNodeHeartbeat);
  const std::vector<Bytes> copies = cleanHeartbeats(60);
  ASSERT_EQ(copies.size(), 3u);
  for (int len = 0; len < 256; ++len) {
    if (len == 9) continue;
    SCOPED_TRACE("len " + std::to_string(len));
    Bytes bad = frame;
    bad[1] = static_cast<std::uint8_t>(len);
    const Parsed p = parseAll(cat({bad, copies[0], copies[1], copies[2]}));
    ASSERT_EQ(p.frames.size(), 3u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(serialise(p.frames[i]), copies[i]);
    EXPECT_EQ(p.counters.bad_length, len > 9 ? 1u : 0u);
    // (A length byte of 0xFD or 0xFE is a start byte too, hunted after the refusal.)
    if (len < kMagicV2) {
      EXPECT_EQ(p.counters.bad_checksum, len > 9 ? 0u : 1u);
    }
  }
  // Longer than the definition even with a right checksum: refused all the same, v2 and v1.
  const Bytes ten(10, 1);
  EXPECT_EQ(parseAll(rawV2(0, Heartbeat::kId, ten, 50)).counters.bad_length, 1u);
  Bytes v1 = cat({Bytes{kMagicV1, 10, 0, 1, 1, 0}, ten});
  const std::uint16_t crc = crcAccumulate(50, crc16(std::span(v1).subspan(1)));
  v1.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  v1.push_back(static_cast<std::uint8_t>(crc >> 8));
  const Parsed p = parseAll(v1);
  EXPECT_EQ(p.counters.bad_length, 1u);
  EXPECT_TRUE(p.frames.empty());
  // Shorter (truncated) with a right checksum: a good frame.
  EXPECT_EQ(parseAll(rawV2(0, Heartbeat::kId, Bytes{1, 2, 3}, 50)).frames.size(), 1u);
}

TEST(MavlinkParser, UnknownIncompatibilityFlagsAreRefused) {
  const Bytes payload = encodePayload(samples()[0]);
  const Bytes good = encodeFrame(samples()[0], {.seq = 1});
  for (int flags : {0x02, 0x03, 0x80, 0x81}) {
    SCOPED_TRACE("flags " + std::to_string(flags));
    const Bytes refused = rawV2(static_cast<std::uint8_t>(flags), Heartbeat::kId, payload, 50);
    ASSERT_TRUE(std::none_of(refused.begin() + 1, refused.end(), isStart));
    const Parsed p = parseAll(cat({refused, good}));
    ASSERT_EQ(p.frames.size(), 1u);
    EXPECT_EQ(serialise(p.frames[0]), good);
    EXPECT_EQ(p.counters.bad_flags, 1u);
    EXPECT_EQ(p.counters.bytes_skipped, refused.size());
  }
}

TEST(MavlinkParser, FramesOfUnknownIdsAreSkippedWhole) {
  const Bytes good = encodeFrame(samples()[4], {.seq = 1});
  // Its payload holds start bytes and what looks like a frame: skipped whole, not hunted through.
  const Bytes payload = cat({Bytes(40, 0xFD), good});
  const Bytes unknown_v2 = rawV2(0, 9999, payload, 0);
  Bytes unknown_v1{kMagicV1, 3, 0, 1, 1, 150, 0xFE, 0xFE, 0xFE, 0x12, 0x34};
  const Parsed p = parseAll(cat({unknown_v2, unknown_v1, good}));
  ASSERT_EQ(p.frames.size(), 1u);
  EXPECT_EQ(serialise(p.frames[0]), good);
  EXPECT_EQ(p.counters.unknown_message, 2u);
  EXPECT_EQ(p.counters.bytes_skipped, 0u);
  EXPECT_THROW(decodePayload(9999, payload), DecodeError);
}

TEST(MavlinkParser, V1AndV2FramesInOneStreamAndAnyChunking) {
  Bytes stream;
  std::vector<Bytes> sent;
  std::uint8_t seq = 0;
  for (const Message& m : samples()) {
    for (int version : {1, 2}) {
      if (version == 1 && messageId(m) > 255) continue;
      sent.push_back(encodeFrame(m, {.seq = ++seq, .version = version}));
      stream.insert(stream.end(), sent.back().begin(), sent.back().end());
    }
  }
  for (std::size_t chunk : {1u, 2u, 7u, 64u, 1000u}) {
    SCOPED_TRACE("chunks of " + std::to_string(chunk));
    StreamParser parser;
    std::vector<Bytes> got;
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      parser.feed(std::span(stream).subspan(at, std::min(chunk, stream.size() - at)));
      while (auto f = parser.next()) got.push_back(serialise(*f));
    }
    EXPECT_EQ(got, sent);
    EXPECT_EQ(parser.counters().bytes_skipped, 0u);
  }
}

}  // namespace
