// gpa-server's channel messages (server/onboard/session/messages.hpp) against independent truth:
// base64 against RFC 4648's test vectors, Foxglove's time and annotation conventions (nanoseconds
// split into sec and nsec; image coordinates from the top-left pixel's corner, so +0.5 on our pixel
// centres), and every schema a JSON object that names its fields.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "server/onboard/session/messages.hpp"

namespace gpa::session {
namespace {

using nlohmann::json;

TEST(SessionMessages, Base64MatchesRfc4648TestVectors) {
  EXPECT_EQ(base64Encode(""), "");
  EXPECT_EQ(base64Encode("f"), "Zg==");
  EXPECT_EQ(base64Encode("fo"), "Zm8=");
  EXPECT_EQ(base64Encode("foo"), "Zm9v");
  EXPECT_EQ(base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(base64Encode(std::string("\xff\xd8\x00\xfe", 4)),
            "/9gA/g==");  // high bits, a NUL, '+' '/' range
}

TEST(SessionMessages, CompressedImageSplitsTheTimeAndCarriesTheJpegAsBase64) {
  const json m = json::parse(
      compressedImageJson(1700000000123456789ull, "fpv", std::string("\xff\xd8\xff\xd9", 4)));
  EXPECT_EQ(m["timestamp"]["sec"], 1700000000u);
  EXPECT_EQ(m["timestamp"]["nsec"], 123456789u);
  EXPECT_EQ(m["frame_id"], "fpv");
  EXPECT_EQ(m["format"], "jpeg");
  EXPECT_EQ(m["data"], "/9j/2Q==");
}

TEST(SessionMessages, AnnotationsUseFoxglovesPixelCornerOrigin) {
  FpvAnnotations a;
  a.raw_gaze = Eigen::Vector2d(0.0, 0.0);  // the top-left pixel's centre
  a.raw_confidence = 1.0;
  a.fixation = Eigen::Vector2d(319.5, 239.5);  // the image centre of a 640 x 480 camera
  a.fixation_state = "fixating";
  a.waypoints = {Eigen::Vector2d(10, 20), Eigen::Vector2d(30, 40)};
  a.trajectory = {{Eigen::Vector2d(1, 2), Eigen::Vector2d(3, 4), Eigen::Vector2d(5, 6)},
                  {Eigen::Vector2d(7, 8)}};
  const json m = json::parse(imageAnnotationsJson(5, a));
  ASSERT_EQ(m["circles"].size(), 2u);
  EXPECT_EQ(m["circles"][0]["position"]["x"], 0.5);
  EXPECT_EQ(m["circles"][0]["position"]["y"], 0.5);
  EXPECT_EQ(m["circles"][1]["position"]["x"], 320.0);
  EXPECT_EQ(m["circles"][1]["position"]["y"], 240.0);
  EXPECT_EQ(m["texts"][0]["text"], "fixating");
  ASSERT_EQ(m["points"].size(), 2u);     // the one-point piece of trajectory is no line
  EXPECT_EQ(m["points"][0]["type"], 3);  // LINE_STRIP
  EXPECT_EQ(m["points"][0]["points"].size(), 3u);
  EXPECT_EQ(m["points"][1]["type"], 1);  // POINTS
  EXPECT_EQ(m["points"][1]["points"][1]["x"], 30.5);
  EXPECT_EQ(m["circles"][0]["timestamp"]["nsec"], 5u);
}

TEST(SessionMessages, SchemasAreObjectsNamingTheirFields) {
  for (const ChannelSchema& s :
       {vehicleStateSchema(), frameTransformSchema(), compressedImageSchema(),
        imageAnnotationsSchema(), sceneUpdateSchema(), planStatsSchema(), sessionMetricsSchema(),
        sessionEventsSchema(), gazeInputSchema(), throttleInputSchema()}) {
    SCOPED_TRACE(s.name);
    const json j = json::parse(s.schema);
    EXPECT_EQ(j["type"], "object");
    EXPECT_FALSE(j["properties"].empty());
  }
  EXPECT_EQ(compressedImageSchema().name, "foxglove.CompressedImage");
  EXPECT_TRUE(json::parse(gazeInputSchema().schema)["properties"].contains("u"));
}

TEST(SessionMessages, PlanStatsWriteNullForWhatWasNotMeasured) {
  PlanStatsMessage m;
  m.status = "hover";
  m.esdf_ms = std::numeric_limits<double>::quiet_NaN();
  const json j = json::parse(planStatsJson(m));
  EXPECT_TRUE(j["esdf_ms"].is_null());
  EXPECT_TRUE(j["solve_ms"].is_null());
  EXPECT_TRUE(j["cost"].is_null());
  EXPECT_TRUE(j["duration"].is_null());
  m.energy = 1.5;
  m.duration = 2.0;
  m.esdf_ms = 1.0;
  const json k = json::parse(planStatsJson(m));
  EXPECT_EQ(k["cost"]["energy"], 1.5);
  EXPECT_EQ(k["solve_ms"], 1.0);
}

TEST(SessionMessages, PlanStatsGiveTheCpuTimeOfEachStage) {
  PlanStatsMessage m;
  m.status = "planned";
  m.esdf_cpu_ms = 1.25;
  m.intent_cpu_ms = 0.25;
  m.optimize_cpu_ms = 2.5;
  m.cpu_ms = 4.0;
  const json j = json::parse(planStatsJson(m));
  EXPECT_EQ(j["esdf_cpu_ms"], 1.25);
  EXPECT_EQ(j["intent_cpu_ms"], 0.25);
  EXPECT_EQ(j["optimize_cpu_ms"], 2.5);
  EXPECT_EQ(j["cpu_ms"], 4.0);
  const json properties = json::parse(planStatsSchema().schema)["properties"];
  for (const char* key : {"esdf_cpu_ms", "intent_cpu_ms", "optimize_cpu_ms"})
    EXPECT_EQ(properties[key]["type"], "number") << key;
}

}  // namespace
}  // namespace gpa::session
