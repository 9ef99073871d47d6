// The Pupil Core client's pure parts: the gaze messages (surfaces.<name> and gaze.) with every bad
// case named, the surface-to-image mapping, the clock offset against analytic round trips, the
// --gaze endpoint's parser, and the surface markers, read back from their SVG and found by
// AprilTag's own detector. The live client against an independent Pupil Capture stand-in (npm
// zeromq + @msgpack/msgpack) is the oracle test tests/oracle/pupil_capture.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "hardware/pupil/clock_offset.hpp"
#include "hardware/pupil/pupil_client.hpp"
#include "hardware/pupil/pupil_messages.hpp"
#include "hardware/pupil/surface_markers.hpp"

namespace {

using gpa::pupil::ClockOffset;
using gpa::pupil::ClockRound;
using gpa::pupil::decodeGaze;
using gpa::pupil::MessageError;
using gpa::pupil::PupilGaze;
using nlohmann::json;

const double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::uint8_t> pack(const json& j) { return json::to_msgpack(j); }

json gazeOnSurface(double x, double y, double confidence, double t, bool on = true) {
  return {{"topic", "gaze.3d.01._on_surface"}, {"norm_pos", {x, y}},
          {"confidence", confidence},          {"on_surf", on},
          {"base_data", {"gaze.3d.01.", t}},   {"timestamp", t}};
}

json surfaceEvent(json gaze, const std::string& name = "fpv") {
  return {{"topic", "surfaces." + name},
          {"name", name},
          {"uid", "1"},
          {"timestamp", 100.0},
          {"gaze_on_surfaces", std::move(gaze)},
          {"fixations_on_surfaces", json::array()}};
}

// decodeGaze's message ("(no error)" when it throws none).
std::string errorOf(const std::string& topic, const std::vector<std::uint8_t>& payload,
                    const std::string& subscription = "surfaces.fpv") {
  try {
    decodeGaze(topic, payload, subscription);
  } catch (const MessageError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(PupilMessages, ASurfaceEventGivesItsGazeInOrder) {
  const auto payload = pack(surfaceEvent(
      {gazeOnSurface(0.25, 0.75, 0.9, 10.0), gazeOnSurface(1.2, -0.1, 0.95, 10.008, false)}));
  const std::vector<PupilGaze> g = decodeGaze("surfaces.fpv", payload, "surfaces.fpv");
  ASSERT_EQ(g.size(), 2u);
  EXPECT_DOUBLE_EQ(g[0].x, 0.25);
  EXPECT_DOUBLE_EQ(g[0].y, 0.75);
  EXPECT_DOUBLE_EQ(g[0].confidence, 0.9);
  EXPECT_DOUBLE_EQ(g[0].timestamp, 10.0);
  EXPECT_TRUE(g[0].on_surface);
  EXPECT_DOUBLE_EQ(g[1].x, 1.2);  // off the surface: kept, flagged
  EXPECT_FALSE(g[1].on_surface);
  // A world frame without gaze is an empty batch, not an error.
  EXPECT_TRUE(
      decodeGaze("surfaces.fpv", pack(surfaceEvent(json::array())), "surfaces.fpv").empty());
}

TEST(PupilMessages, AGazeDatumOfTheWorldCamera) {
  const json datum = {{"topic", "gaze.3d.01."},
                      {"norm_pos", {0.5, 0.4}},
                      {"confidence", 0.8},
                      {"timestamp", 12.5},
                      {"gaze_point_3d", {1, 2, 3}}};
  const std::vector<PupilGaze> g = decodeGaze("gaze.3d.01.", pack(datum), "gaze.");
  ASSERT_EQ(g.size(), 1u);
  EXPECT_DOUBLE_EQ(g[0].x, 0.5);
  EXPECT_DOUBLE_EQ(g[0].y, 0.4);
  EXPECT_TRUE(g[0].on_surface);
}

TEST(PupilMessages, TheSurfaceIsTheFpvImageWithItsOriginMovedToTheTop) {
  PupilGaze g;
  g.x = 0.2;
  g.y = 0.9;  // near the surface's top (origin bottom-left)
  double u = 0, v = 0;
  gpa::pupil::surfaceToImage(g, u, v);
  EXPECT_DOUBLE_EQ(u, 0.2);
  EXPECT_NEAR(v, 0.1, 1e-15);  // near the image's top (origin top-left)
}

TEST(PupilMessages, EveryBadMessageIsNamed) {
  const std::string T = "surfaces.fpv";
  struct Case {
    const char* what;
    std::string topic;
    std::vector<std::uint8_t> payload;
    std::string expected;  // a part of the message
  };
  json not_finite = surfaceEvent({gazeOnSurface(kNaN, 0.5, 0.9, 1.0)});
  json many = surfaceEvent(json::array());
  for (int i = 0; i < 1001; ++i) many["gaze_on_surfaces"].push_back(gazeOnSurface(0.5, 0.5, 1, i));
  json no_conf = surfaceEvent({gazeOnSurface(0.5, 0.5, 0.9, 1.0)});
  no_conf["gaze_on_surfaces"][0].erase("confidence");
  json on_surf_text = surfaceEvent({gazeOnSurface(0.5, 0.5, 0.9, 1.0)});
  on_surf_text["gaze_on_surfaces"][0]["on_surf"] = "yes";
  json three = surfaceEvent({gazeOnSurface(0.5, 0.5, 0.9, 1.0)});
  three["gaze_on_surfaces"][0]["norm_pos"] = {0.1, 0.2, 0.3};
  json no_gaze = surfaceEvent(json::array());
  no_gaze.erase("gaze_on_surfaces");
  json ts_inf = surfaceEvent({gazeOnSurface(0.5, 0.5, 0.9, 1.0)});
  ts_inf["gaze_on_surfaces"][0]["timestamp"] = std::numeric_limits<double>::infinity();
  std::vector<std::uint8_t> truncated = pack(surfaceEvent({gazeOnSurface(0.5, 0.5, 0.9, 1.0)}));
  truncated.resize(truncated.size() / 2);
  const std::vector<Case> cases = {
      {"not MessagePack (0xc1 is never used)", T, {0xc1}, "surfaces.fpv: not MessagePack"},
      {"cut short", T, truncated, "surfaces.fpv: not MessagePack"},
      {"empty", T, {}, "surfaces.fpv: not MessagePack"},
      {"not a map", T, pack(json::array({1, 2})), "surfaces.fpv: expected an object"},
      {"another surface's name", T, pack(surfaceEvent(json::array(), "screen")),
       "surfaces.fpv: name: expected the surface \"fpv\", got \"screen\""},
      {"no gaze list", T, pack(no_gaze), "surfaces.fpv: gaze_on_surfaces: missing required field"},
      {"NaN", T, pack(not_finite), "surfaces.fpv: gaze_on_surfaces[0].norm_pos[0]: must be finite"},
      {"an infinite time", T, pack(ts_inf), "gaze_on_surfaces[0].timestamp: must be finite"},
      {"confidence over 1", T, pack(surfaceEvent({gazeOnSurface(0.5, 0.5, 1.5, 1.0)})),
       "surfaces.fpv: gaze_on_surfaces[0].confidence: 1.5 is outside 0.0..1.0"},
      {"confidence under 0", T, pack(surfaceEvent({gazeOnSurface(0.5, 0.5, -0.1, 1.0)})),
       "gaze_on_surfaces[0].confidence: -0.1 is outside 0.0..1.0"},
      {"no confidence", T, pack(no_conf), "gaze_on_surfaces[0].confidence: missing required field"},
      {"on_surf not a boolean", T, pack(on_surf_text),
       "gaze_on_surfaces[0].on_surf: expected true or false, got \"yes\""},
      {"three coordinates", T, pack(three), "gaze_on_surfaces[0].norm_pos: expected an array of 2"},
      {"too many gaze data", T, pack(many),
       "gaze_on_surfaces: 1001 entries, over the limit of 1000"},
      {"a surface's name that only begins alike", "surfaces.fpv2", pack(surfaceEvent({})),
       "surfaces.fpv2: not the subscribed topic (surfaces.fpv)"},
      {"a wrong topic", "pupil.0.3d", pack(surfaceEvent({})),
       "pupil.0.3d: not the subscribed topic (surfaces.fpv)"},
      {"over 1 MiB", T, std::vector<std::uint8_t>((1 << 20) + 1, 0x90),
       "surfaces.fpv: 1048577 bytes, over the limit of 1048576"},
  };
  for (const Case& c : cases) {
    const std::string e = errorOf(c.topic, c.payload);
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.what << ": " << e;
  }
  // A gaze subscription takes any gaze. topic, nothing else.
  EXPECT_NE(errorOf("surfaces.fpv", pack(surfaceEvent({})), "gaze.").find("not the subscribed"),
            std::string::npos);
  json datum = {{"norm_pos", {0.5, 0.4}}, {"confidence", 0.8}, {"timestamp", 12.5}};
  datum.erase("timestamp");
  EXPECT_NE(errorOf("gaze.3d.1.", pack(datum), "gaze.").find("gaze.3d.1.: timestamp: missing"),
            std::string::npos);
}

// Seeded mutations of a valid surface event's MessagePack (a byte replaced, dropped or repeated,
// the payload cut short, up to eight edits) and seeded random payloads: each either decodes into
// gaze that passes every check (finite, confidence 0..1) or throws MessageError naming the topic,
// and nothing else.
TEST(PupilMessages, MutatedAndRandomPayloadsDecodeOrFailWithAMessageError) {
  const std::vector<std::uint8_t> valid =
      pack(surfaceEvent({gazeOnSurface(0.25, 0.75, 0.9, 10.0), gazeOnSurface(0.5, 0.5, 0.8, 10.01),
                         gazeOnSurface(0.1, 0.2, 0.7, 10.02, false)}));
  std::mt19937 rng(20261223);
  int decoded = 0, refused = 0;
  auto judge = [&](const std::vector<std::uint8_t>& payload) {
    try {
      for (const PupilGaze& g : decodeGaze("surfaces.fpv", payload, "surfaces.fpv")) {
        EXPECT_TRUE(std::isfinite(g.x) && std::isfinite(g.y) && std::isfinite(g.timestamp));
        EXPECT_GE(g.confidence, 0.0);
        EXPECT_LE(g.confidence, 1.0);
      }
      ++decoded;
    } catch (const MessageError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("surfaces.fpv: ", 0), 0u) << e.what();
      ++refused;
    }
  };
  for (int i = 0; i < 5000; ++i) {
    std::vector<std::uint8_t> m = valid;
    const int edits = 1 + static_cast<int>(rng() % 8);
    for (int k = 0; k < edits && !m.empty(); ++k) {
      const std::size_t at = rng() % m.size();
      switch (rng() % 4) {
        case 0:
          m[at] = static_cast<std::uint8_t>(rng());
          break;
        case 1:
          m.erase(m.begin() + static_cast<std::ptrdiff_t>(at));
          break;
        case 2:
          m.insert(m.begin() + static_cast<std::ptrdiff_t>(at), m[at]);
          break;
        default:
          m.resize(at);
          break;
      }
    }
    judge(m);
  }
  for (int i = 0; i < 2000; ++i) {
    std::vector<std::uint8_t> m(rng() % 64);
    for (auto& b : m) b = static_cast<std::uint8_t>(rng());
    judge(m);
  }
  EXPECT_GT(decoded, 0);  // some edits are harmless (a digit of a float)
  EXPECT_GT(refused, 5000);
}

TEST(ClockOffset, SymmetricRoundsGiveTheOffsetExactly) {
  // The device's clock runs 1234.5 s ahead; every round takes 2 ms, 1 ms each way.
  ClockOffset c;
  EXPECT_FALSE(c.offset().has_value());
  for (int i = 0; i < 5; ++i) {
    const double sent = 10.0 + i;
    ASSERT_TRUE(c.add({sent, sent + 0.002, sent + 0.001 + 1234.5}));
  }
  EXPECT_NEAR(*c.offset(), 1234.5, 1e-9);
  EXPECT_NEAR(*c.roundTrip(), 0.002, 1e-9);
  EXPECT_NEAR(c.toLocal(1234.5 + 20.0), 20.0, 1e-9);
}

TEST(ClockOffset, TheShortestRoundIsTrustedAndItsErrorIsBoundedByHalfOfIt) {
  // Queueing delays the answer asymmetrically: a round of 40 ms with 39 ms on the way back reads
  // the device 19 ms early; the 0.4 ms round is within 0.2 ms of the truth.
  ClockOffset c;
  const double K = -50.0;
  c.add({1.0, 1.040, 1.001 + K});
  c.add({2.0, 2.0004, 2.0001 + K});
  c.add({3.0, 3.010, 3.009 + K});
  EXPECT_NEAR(*c.roundTrip(), 0.0004, 1e-12);
  EXPECT_NEAR(*c.offset(), K, 0.0002);
}

TEST(ClockOffset, ADeviceClockSetAnewIsFollowedWithinTheWindow) {
  ClockOffset c(4);
  c.add({0.0, 0.0001, 100.0});  // the shortest round ever, before the device's clock was set
  for (int i = 1; i <= 4; ++i) c.add({double(i), i + 0.001, i + 0.0005 + 7.0});
  EXPECT_NEAR(*c.offset(), 7.0, 1e-9);
  EXPECT_EQ(c.rounds(), 4u);
}

TEST(ClockOffset, RoundsThatCannotBeTrueAreRefused) {
  ClockOffset c;
  EXPECT_FALSE(c.add({2.0, 1.0, 5.0}));  // answered before it was sent
  EXPECT_FALSE(c.add({kNaN, 1.0, 5.0}));
  EXPECT_FALSE(c.add({1.0, 1.1, kNaN}));
  EXPECT_EQ(c.rounds(), 0u);
}

TEST(PupilEndpoint, TheGazeOptionIsReadWithItsDefaults) {
  using gpa::pupil::parsePupilEndpoint;
  auto e = parsePupilEndpoint("pupil:tcp://127.0.0.1:50021?surface=fpv");
  EXPECT_EQ(e.host, "127.0.0.1");
  EXPECT_EQ(e.port, 50021);
  EXPECT_EQ(e.surface, "fpv");
  EXPECT_EQ(e.remote(), "tcp://127.0.0.1:50021");
  EXPECT_EQ(e.subscription(), "surfaces.fpv");
  EXPECT_EQ(e.spec(), "pupil:tcp://127.0.0.1:50021?surface=fpv");
  e = parsePupilEndpoint("pupil:tcp://capture.local");  // Pupil Remote's default port
  EXPECT_EQ(e.port, 50020);
  EXPECT_EQ(e.subscription(), "gaze.");
  e = parsePupilEndpoint("pupil:tcp://[::1]:6000");
  EXPECT_EQ(e.host, "::1");
  EXPECT_EQ(e.remote(), "tcp://[::1]:6000");
}

TEST(PupilEndpoint, BadOptionsAreNamed) {
  auto error = [](const std::string& spec) {
    try {
      gpa::pupil::parsePupilEndpoint(spec);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(error("pupil:udp://h:1").find("expected pupil:tcp://HOST"), std::string::npos);
  EXPECT_NE(error("pupil:tcp://:50020").find("no host"), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h:0").find("port: expected 1..65535, got \"0\""), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h:99999").find("port: expected 1..65535"), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h:").find("port: expected 1..65535, got \"\""), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h:1x").find("port: expected"), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h?surface=").find("surface: expected a name"), std::string::npos);
  EXPECT_NE(error("pupil:tcp://h?screen=fpv").find("unknown option \"screen=fpv\""),
            std::string::npos);
  EXPECT_NE(error("pupil:tcp://[::1:5").find("unclosed ["), std::string::npos);
}

// The modules of a markerSvg, read back from its path ("M<c> <r>h1v1h-1z" per black module).
std::vector<bool> modulesOfSvg(const std::string& svg, int size) {
  std::vector<bool> black(static_cast<std::size_t>(size * size), false);
  const std::size_t d = svg.find(" d=\"");
  for (std::size_t i = svg.find('M', d); i != std::string::npos && i < svg.find('"', d + 4);
       i = svg.find('M', i + 1)) {
    int c = 0, r = 0;
    EXPECT_EQ(std::sscanf(svg.c_str() + i, "M%d %dh1v1h-1z", &c, &r), 2);
    black[static_cast<std::size_t>(r * size + c)] = true;
  }
  return black;
}

TEST(SurfaceMarkers, EachMarkerIsFoundByAprilTagsDetectorWithItsIdAndCorners) {
  apriltag_family_t* family = tag36h11_create();
  apriltag_detector_t* detector = apriltag_detector_create();
  apriltag_detector_add_family(detector, family);
  detector->quad_decimate = 1.0f;
  detector->nthreads = 1;
  const int scale = 8, margin = 16;
  for (int id : {0, 1, 2, 3, 586}) {
    const gpa::pupil::MarkerImage m = gpa::pupil::tag36h11Marker(id);
    ASSERT_EQ(m.size, 12);  // 10 of the family's modules and one white module around
    const std::string svg = gpa::pupil::markerSvg(m);
    ASSERT_NE(svg.find("viewBox=\"0 0 12 12\""), std::string::npos);
    const std::vector<bool> black = modulesOfSvg(svg, m.size);
    EXPECT_EQ(black, m.black) << "the SVG of marker " << id << " does not hold its modules";
    // The SVG's modules drawn 8 pixels each on a white (grey) page, as a camera would see them.
    const int side = m.size * scale + 2 * margin;
    std::vector<std::uint8_t> pixels(static_cast<std::size_t>(side * side));
    for (int y = 0; y < side; ++y)
      for (int x = 0; x < side; ++x) {
        const int r = (y - margin) / scale, c = (x - margin) / scale;
        const bool inside = y >= margin && x >= margin && r < m.size && c < m.size;
        pixels[static_cast<std::size_t>(y * side + x)] =
            inside ? (black[static_cast<std::size_t>(r * m.size + c)] ? 20 : 235) : 200;
      }
    image_u8_t page{side, side, side, pixels.data()};
    zarray_t* found = apriltag_detector_detect(detector, &page);
    ASSERT_EQ(zarray_size(found), 1) << "marker " << id;
    apriltag_detection_t* det = nullptr;
    zarray_get(found, 0, &det);
    EXPECT_EQ(det->id, id);
    EXPECT_EQ(det->hamming, 0);
    // The black border's outer corners: modules 2..10 of 12 (quiet and white rings outside).
    const double lo = margin + 2 * scale, hi = margin + 10 * scale;
    for (int k = 0; k < 4; ++k) {
      EXPECT_TRUE(std::abs(det->p[k][0] - lo) < 1.5 || std::abs(det->p[k][0] - hi) < 1.5)
          << "marker " << id << " corner " << k << " x " << det->p[k][0];
      EXPECT_TRUE(std::abs(det->p[k][1] - lo) < 1.5 || std::abs(det->p[k][1] - hi) < 1.5)
          << "marker " << id << " corner " << k << " y " << det->p[k][1];
    }
    EXPECT_NEAR(det->c[0], 0.5 * (lo + hi), 1.0);
    apriltag_detections_destroy(found);
  }
  apriltag_detector_destroy(detector);
  tag36h11_destroy(family);
}

TEST(SurfaceMarkers, IdsOutsideTheFamilyAreRefused) {
  EXPECT_THROW(gpa::pupil::tag36h11Marker(-1), std::invalid_argument);
  EXPECT_THROW(gpa::pupil::tag36h11Marker(587), std::invalid_argument);
  EXPECT_THROW(gpa::pupil::tag36h11Marker(0, -1), std::invalid_argument);
}

}  // namespace
