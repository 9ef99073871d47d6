// Offline re-planning (gpa-plan replay: server/offline/plan/recorded_flight, flight_replan) and
// the flight config it rests on (server/onboard/runtime/runtime_config_io):
//   - the flight config's JSON reads back to the bit, names a bad or unknown field, and a
//     hand-written document sets exactly the members it names;
//   - a recorded gpa-eval trial (gaze, and the RC baseline) re-run on its recorded inputs gives
//     every replan and every setpoint to the bit, as many as the trial itself counted;
//   - with J_vis off the plans differ, and the report names the change and the differing terms;
//   - a recording cut short re-runs as far as it goes and says where it ends; one that lost a depth
//     frame names it and re-runs exactly up to it;
//   - a file that is not a flight recording is refused, naming it.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "hardware/sim/scenario.hpp"
#include "server/files/mcap/mcap_reader.hpp"
#include "server/files/mcap/mcap_writer.hpp"
#include "server/offline/eval/trial.hpp"
#include "server/offline/plan/flight_replan.hpp"
#include "server/onboard/runtime/runtime_config_io.hpp"
#include "tests/common/gpa_plan_runner.hpp"

namespace gpa::server {
namespace {

using nlohmann::json;

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(FlightConfigJson, ReadsBackToTheBit) {
  runtime::FlightConfig c;
  c.rc = true;
  c.runtime.planner.intent.filter.window = 7;
  c.runtime.planner.intent.filter.max_age = 0.1 + 0.2;  // not a short decimal
  c.runtime.planner.intent.topology.eps = 1.0 / 3.0;
  c.runtime.planner.intent.topology.ground_height.reset();
  c.runtime.planner.intent.target.pass_shift = 0.7;
  c.runtime.planner.intent.throttle.max_speed = 2.5;
  c.runtime.planner.grid.size = Eigen::Vector3d(12.0, 8.0, 3.5);
  c.runtime.planner.grid.virtual_floor = 0.0;
  c.runtime.planner.grid.virtual_ceiling = 2.0 / 3.0;
  c.runtime.planner.grid.skip_shared_end_voxels = false;
  c.runtime.planner.optimizer.weights.visibility = 0.0;
  c.runtime.planner.optimizer.drone_radius = 0.27;
  c.runtime.planner.search.max_expansions = 12345;
  c.runtime.yaw.max_rate = 1.25;
  c.runtime.fly_on_after_failure = false;
  c.runtime.stale_input_s = std::exp(-1.0);
  c.depth_camera.intrinsics.fx = 200.0 / 3.0;
  c.fpv_camera.intrinsics.width = 1280;
  const std::string text = runtime::flightConfigJson(c);
  const runtime::FlightConfig back = runtime::parseFlightConfig(text);
  EXPECT_EQ(runtime::flightConfigJson(back), text);
  EXPECT_TRUE(back.rc);
  EXPECT_EQ(back.runtime.planner.intent.filter.window, 7);
  EXPECT_TRUE(sameBits(back.runtime.planner.intent.filter.max_age, 0.1 + 0.2));
  EXPECT_TRUE(sameBits(back.runtime.planner.intent.topology.eps, 1.0 / 3.0));
  EXPECT_FALSE(back.runtime.planner.intent.topology.ground_height);
  EXPECT_EQ(back.runtime.planner.grid.size, Eigen::Vector3d(12.0, 8.0, 3.5));
  ASSERT_TRUE(back.runtime.planner.grid.virtual_ceiling);
  EXPECT_TRUE(sameBits(*back.runtime.planner.grid.virtual_ceiling, 2.0 / 3.0));
  EXPECT_FALSE(back.runtime.planner.grid.skip_shared_end_voxels);
  EXPECT_EQ(back.runtime.planner.optimizer.weights.visibility, 0.0);
  EXPECT_EQ(back.runtime.planner.search.max_expansions, 12345u);
  EXPECT_FALSE(back.runtime.fly_on_after_failure);
  EXPECT_TRUE(sameBits(back.runtime.stale_input_s, std::exp(-1.0)));
  EXPECT_TRUE(sameBits(back.depth_camera.intrinsics.fx, 200.0 / 3.0));
  EXPECT_EQ(back.fpv_camera.intrinsics.width, 1280);
  EXPECT_TRUE(back.fpv_camera.body_from_camera.isApprox(c.fpv_camera.body_from_camera, 0.0));
}

TEST(FlightConfigJson, AHandWrittenDocumentSetsWhatItNamesAndNothingElse) {
  const runtime::FlightConfig c = runtime::parseFlightConfig(
      R"({"runtime": {"planner": {"intent": {"filter": {"window": 12}}, "grid": {"resolution": 0.2}},
                      "yaw": {"max_rate": 1.5}, "new_fixation_px": 25}})");
  const runtime::RuntimeConfig d;
  EXPECT_EQ(c.runtime.planner.intent.filter.window, 12);
  EXPECT_EQ(c.runtime.planner.grid.resolution, 0.2);
  EXPECT_EQ(c.runtime.yaw.max_rate, 1.5);
  EXPECT_EQ(c.runtime.new_fixation_px, 25.0);
  EXPECT_EQ(c.runtime.planner.intent.filter.min_confidence, d.planner.intent.filter.min_confidence);
  EXPECT_EQ(c.runtime.stale_input_s, d.stale_input_s);
  EXPECT_EQ(c.runtime.planner.optimizer.weights.visibility, d.planner.optimizer.weights.visibility);
  EXPECT_FALSE(c.rc);
}

TEST(FlightConfigJson, ABadOrUnknownFieldIsNamed) {
  auto error = [](const std::string& text) {
    try {
      runtime::parseFlightConfig(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  const std::string unknown = error(R"({"runtime": {"planner": {"grid": {"bogus": 1}}}})");
  EXPECT_NE(unknown.find("runtime.planner.grid"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("bogus"), std::string::npos) << unknown;
  const std::string negative = error(R"({"runtime": {"stale_input_s": -1}})");
  EXPECT_NE(negative.find("stale_input_s"), std::string::npos) << negative;
  const std::string type = error(R"({"runtime": {"yaw": {"max_rate": "fast"}}})");
  EXPECT_NE(type.find("runtime.yaw.max_rate"), std::string::npos) << type;
  EXPECT_NE(error(R"({"intent": "joystick"})").find("intent"), std::string::npos);
  EXPECT_NE(error("{not json").find("malformed"), std::string::npos);
}

// A short recorded trial of the racing course.
struct RecordedTrial {
  test::TempDir dir;
  std::filesystem::path file;
  eval::TrialResult result;
  explicit RecordedTrial(sim::OperatorKind kind, double seconds = 6.0) {
    eval::TrialConfig c;
    c.operator_kind = kind;
    c.seed = 11;
    c.time_limit_s = seconds;
    file = c.record_file = dir.path / "trial.mcap";
    result = eval::runTrial(sim::loadScenario("racing"), c);
  }
};

void expectReproduced(const RecordedTrial& trial) {
  const RecordedFlight flight = readRecordedFlight(trial.file);
  EXPECT_EQ(flight.note, "");
  EXPECT_TRUE(flight.file_complete);
  EXPECT_NEAR(static_cast<double>(flight.ticks.size()), trial.result.stats.depth_frames * 10.0,
              12.0);  // 100 Hz ticks, 10 Hz frames
  const FlightReplan r = replanFlight(flight, flight.config.runtime);
  EXPECT_TRUE(r.config_changes.empty());
  EXPECT_GT(r.recorded_replans, 20);
  EXPECT_EQ(r.recorded_replans, static_cast<int>(trial.result.stats.history.size()));
  EXPECT_EQ(r.rerun_replans, r.recorded_replans);
  EXPECT_EQ(r.replans_identical, r.recorded_replans);
  for (const ReplanComparison& c : r.replans)
    EXPECT_TRUE(c.differing.empty()) << "t = " << c.t << ": " << c.differing.front();
  EXPECT_EQ(r.setpoints_identical, r.ticks);
  EXPECT_EQ(r.max_setpoint_distance, 0.0);
  EXPECT_TRUE(r.reproduced);
  // The re-run's own counts are the trial's.
  EXPECT_EQ(r.rerun_stats.planned, trial.result.stats.planned);
  EXPECT_EQ(r.rerun_stats.failures, trial.result.stats.failures);
  EXPECT_EQ(r.rerun_stats.brakes, trial.result.stats.brakes);
  EXPECT_EQ(r.rerun_stats.gaze_samples, trial.result.stats.gaze_samples);
}

TEST(FlightReplan, AGazeTrialIsReproducedToTheBit) {
  expectReproduced(RecordedTrial(sim::OperatorKind::kGaze));
}

TEST(FlightReplan, AnRcTrialIsReproducedToTheBit) {
  expectReproduced(RecordedTrial(sim::OperatorKind::kRc));
}

TEST(FlightReplan, WithJvisOffThePlansDifferAndTheReportSaysHow) {
  const RecordedTrial trial(sim::OperatorKind::kGaze);
  const RecordedFlight flight = readRecordedFlight(trial.file);
  runtime::RuntimeConfig config = flight.config.runtime;
  const double weight = config.planner.optimizer.weights.visibility;
  ASSERT_GT(weight, 0.0);
  config.planner.optimizer.weights.visibility = 0.0;
  const FlightReplan r = replanFlight(flight, config);
  ASSERT_EQ(r.config_changes.size(), 1u);
  EXPECT_EQ(r.config_changes[0].rfind("runtime.planner.optimizer.weights.visibility: ", 0), 0u)
      << r.config_changes[0];
  EXPECT_FALSE(r.reproduced);
  EXPECT_LT(r.replans_identical, r.recorded_replans / 2);
  int visibility_differs = 0;
  for (const ReplanComparison& c : r.replans)
    for (const std::string& k : c.differing) visibility_differs += k == "cost.visibility";
  EXPECT_GT(visibility_differs, r.recorded_replans / 2);
  EXPECT_GT(r.max_setpoint_distance, 0.01);
  const json report = json::parse(flightReplanJson(flight, r));
  EXPECT_EQ(report["reproduced"], false);
  EXPECT_EQ(report["replans"]["list"].size(), r.replans.size());
  EXPECT_EQ(report["replans"]["list"][5]["rerun"]["cost"]["visibility"], 0.0);
}

TEST(FlightReplan, ARecordingCutShortIsReproducedAsFarAsItGoes) {
  const RecordedTrial trial(sim::OperatorKind::kGaze, 10.0);
  std::filesystem::resize_file(trial.file, std::filesystem::file_size(trial.file) / 2);
  const RecordedFlight flight = readRecordedFlight(trial.file);
  EXPECT_FALSE(flight.file_complete);
  EXPECT_NE(flight.note.find("ends early: byte"), std::string::npos) << flight.note;
  ASSERT_GT(flight.ticks.size(), 100u);
  EXPECT_LT(flight.ticks.back().t, trial.result.trace.samples.back().t - 1.0);
  const FlightReplan r = replanFlight(flight, flight.config.runtime);
  EXPECT_EQ(r.setpoints_identical, r.ticks);
  EXPECT_GE(r.replans_identical, r.recorded_replans);
  EXPECT_TRUE(r.reproduced);
}

// A copy of a recording without the n-th message of `topic` (as a slow disk's drop leaves it).
void copyWithout(const std::filesystem::path& from, const std::filesystem::path& to,
                 const std::string& topic, std::uint32_t n) {
  mcap::McapReader reader(from);
  mcap::McapWriter writer(to, {});
  std::map<std::uint16_t, std::uint16_t> schema_ids, channel_ids;
  std::map<std::uint16_t, std::string> topics;
  mcap::ScanVisitor v;
  v.schema = [&](const mcap::Schema& s) {
    schema_ids[s.id] = writer.addSchema(s.name, s.encoding, s.data);
  };
  v.channel = [&](const mcap::Channel& c) {
    topics[c.id] = c.topic;
    channel_ids[c.id] =
        writer.addChannel(schema_ids.at(c.schema_id), c.topic, c.message_encoding, c.metadata);
  };
  v.message = [&](const mcap::Message& m) {
    if (topics.at(m.channel_id) == topic && m.sequence == n) return;
    mcap::Message copy = m;
    copy.channel_id = channel_ids.at(m.channel_id);
    writer.write(copy);
  };
  v.attachment = [&](const mcap::Attachment& a) { writer.attach(a); };
  v.metadata = [&](const mcap::Metadata& m) { writer.addMetadata(m); };
  ASSERT_FALSE(reader.scan(v).fault);
  writer.close();
}

TEST(FlightReplan, ADroppedDepthFrameIsNamedAndTheReRunIsExactUpToIt) {
  const RecordedTrial trial(sim::OperatorKind::kGaze);
  const std::filesystem::path gap = trial.dir.path / "gap.mcap";
  copyWithout(trial.file, gap, "/input/depth", 30);  // about 3 s in
  const RecordedFlight flight = readRecordedFlight(gap);
  EXPECT_NE(flight.note.find("dropped the depth frame taken at t = "), std::string::npos)
      << flight.note;
  EXPECT_NEAR(flight.inputs_complete_until, 3.0, 0.2);
  const FlightReplan r = replanFlight(flight, flight.config.runtime);
  for (const ReplanComparison& c : r.replans) {
    if (c.t < flight.inputs_complete_until) {
      EXPECT_TRUE(c.differing.empty()) << "t = " << c.t;
    }
  }
  ASSERT_TRUE(r.first_setpoint_difference_t);  // the frame is missing: the plans part after it
  EXPECT_GE(*r.first_setpoint_difference_t, flight.inputs_complete_until);
  EXPECT_TRUE(r.reproduced);  // (as far as the inputs are whole)
}

TEST(FlightReplan, AFileThatIsNotAFlightRecordingIsRefusedNamingIt) {
  test::TempDir dir;
  const std::filesystem::path text = dir.path / "notes.mcap";
  std::ofstream(text) << "not a recording";
  try {
    readRecordedFlight(text);
    FAIL() << "read a text file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("notes.mcap"), std::string::npos) << e.what();
  }
  // An MCAP file without the flight config (someone else's recording).
  const std::filesystem::path other = dir.path / "other.mcap";
  {
    mcap::McapWriter w(other, {});
    const std::uint16_t s = w.addSchema("x", "jsonschema", "{}");
    w.write(w.addChannel(s, "/x", "json"), 0, 1, 1, "{}");
    w.close();
  }
  try {
    readRecordedFlight(other);
    FAIL() << "read a recording without its flight config";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("config/flight.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("other.mcap"), std::string::npos) << e.what();
  }
  EXPECT_THROW(readRecordedFlight(dir.path / "missing.mcap"), InputError);
}

}  // namespace
}  // namespace gpa::server
