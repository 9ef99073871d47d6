// gpa-eval experiment NAME as a user runs it, shortened (two seeds, a time limit): every preset
// prints each arm with its interval and the paper's result, and writes data.json and its SVG
// plots; the intervals are checked against hand-worked Student's t values.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "common/gpa_plan_runner.hpp"
#include "server/offline/eval/experiment.hpp"
#include "server/offline/eval/svg_plot.hpp"

namespace gpa::test {
namespace {

TEST(Experiment, IntervalsAreStudentsT) {
  // 1..5: mean 3, s = sqrt(2.5), se = s / sqrt(5) = 0.70711; t(0.975, 4) = 2.776445.
  const eval::Interval i = eval::meanInterval({1, 2, 3, 4, 5});
  EXPECT_EQ(i.n, 5);
  EXPECT_DOUBLE_EQ(i.mean, 3.0);
  ASSERT_TRUE(i.low && i.high);
  EXPECT_NEAR(*i.high - 3.0, 2.776445 * std::sqrt(0.5), 1e-5);
  EXPECT_NEAR(3.0 - *i.low, 2.776445 * std::sqrt(0.5), 1e-5);
  // Ten values alike: no spread, no width. One value: a mean without bounds.
  const eval::Interval same = eval::meanInterval(std::vector<double>(10, 2.5));
  EXPECT_EQ(*same.low, 2.5);
  EXPECT_EQ(*same.high, 2.5);
  const eval::Interval one = eval::meanInterval({4.0});
  EXPECT_EQ(one.mean, 4.0);
  EXPECT_FALSE(one.low.has_value());
  // t(0.975, 9) = 2.262157 (ten seeds, the presets' default).
  std::vector<double> ten;
  for (int k = 0; k < 10; ++k) ten.push_back(k % 2);  // s = sqrt(10/36)
  const eval::Interval t = eval::meanInterval(ten);
  EXPECT_NEAR(*t.high - 0.5, 2.262157 * std::sqrt(10.0 / 36.0 / 10.0), 1e-5);
}

struct Preset {
  std::string name;
  double time_limit;
  std::vector<std::string> arms, plots;
  std::string paper;
};

TEST(Experiment, PlotTicksAreRoundNumbers) {
  // All zeros around 0 (a rate of 0 %): the axis runs -0.6 .. 0.6 in steps of 0.2, and its
  // middle tick is 0, not the 5.55e-17 that adding 0.2 up from -0.6 gives.
  const std::string svg = eval::boxPlotSvg("S", "%", {{"a", {0.0, 0.0}, 0.0, 0.0, 0.0}});
  EXPECT_NE(svg.find(">0</text>"), std::string::npos) << svg;
  EXPECT_EQ(svg.find("e-1"), std::string::npos) << svg;
  for (const char* tick : {">-0.6<", ">-0.4<", ">-0.2<", ">0.2<", ">0.4<", ">0.6<"})
    EXPECT_NE(svg.find(tick), std::string::npos) << tick;
}

TEST(Experiment, EveryPresetReportsItsArmsTheirIntervalsAndThePaper) {
  const Preset presets[] = {
      {"speed",
       10.0,
       {"MINCO (ours), J_vis off", "EGO-Planner B-spline"},
       {"speed-mean-speed.svg", "speed-speed.svg"},
       "Fig. 7"},
      {"racing",
       10.0,
       {"gaze (ours)", "RC method"},
       {"racing-s.svg", "racing-t-s.svg", "racing-speed.svg"},
       "Fig. 9"},
      {"maze", 8.0, {"PA (ours)", "NoPA"}, {"maze-first-seen-so1.svg"}, "Fig. 12"},
      {"visibility",
       8.0,
       {"Eq. 16 (ours)", "IROS'21 Eq. 19"},
       {"visibility-first-seen-mean-of-so1-3.svg"},
       "Fig. 5"},
      {"indoor",
       14.0,
       {"gaze (ours)"},
       {"indoor-time-over-the-first-11-m.svg", "indoor-speed.svg"},
       "7.5 s (Table I)"},
      {"outdoor", 10.0, {"gaze (ours)"}, {"outdoor-max-speed.svg"}, "1.96 m/s"},
  };
  for (const Preset& p : presets) {
    TempDir dir;
    const PlanRun r = runCommand(
        GPA_EVAL_EXE, "experiment " + p.name + " --seeds 2 --seed 7 --quiet --time-limit " +
                          std::to_string(p.time_limit) + " --out " + dir.path.string());
    ASSERT_EQ(r.exit_code, 0) << p.name << ": " << r.err;
    EXPECT_NE(r.out.find("2 seeds from 7 per arm"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("operator error budget (every arm): direction 1.00 deg"),
              std::string::npos);
    EXPECT_NE(r.out.find("95 % confidence"), std::string::npos);
    EXPECT_NE(r.out.find(p.paper), std::string::npos) << r.out;
    for (const std::string& arm : p.arms) EXPECT_NE(r.out.find(arm), std::string::npos) << arm;
    const nlohmann::json data = nlohmann::json::parse(readTextFile(dir.path / "data.json"));
    EXPECT_EQ(data["experiment"], p.name);
    EXPECT_EQ(data["seeds"], 2);
    ASSERT_EQ(data["arms"].size(), p.arms.size());
    for (const auto& arm : data["arms"]) {
      ASSERT_EQ(arm["trials"].size(), 2u);
      EXPECT_EQ(arm["trials"][0]["seed"], 7);
      EXPECT_EQ(arm["trials"][1]["seed"], 8);
    }
    for (const auto& m : data["metrics"]) {
      ASSERT_EQ(m["arms"].size(), p.arms.size()) << m.dump();
      for (const auto& a : m["arms"]) {
        EXPECT_LE(a["values"].size(), 2u);
        if (a["low"].is_number() && a["high"].is_number()) {
          EXPECT_LE(a["low"].get<double>(), a["mean"].get<double>()) << m.dump();
          EXPECT_LE(a["mean"].get<double>(), a["high"].get<double>()) << m.dump();
        }
      }
      if (p.arms.size() == 2 && m["metric"] != "T_s") {
        EXPECT_TRUE(m.contains("difference")) << m.dump();
      }
    }
    for (const std::string& plot : p.plots) {
      const std::string svg = readTextFile(dir.path / plot);
      EXPECT_EQ(svg.rfind("<svg xmlns=\"http://www.w3.org/2000/svg\"", 0), 0u) << plot;
      EXPECT_NE(svg.find("</svg>"), std::string::npos) << plot;
    }
  }
  // A name that is not a preset, and none.
  TempDir dir;
  const PlanRun bad = runCommand(GPA_EVAL_EXE, "experiment speedway --out " + dir.path.string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(
      bad.err.find("unknown experiment \"speedway\" (available: speed, racing, maze, visibility, "
                   "indoor, outdoor)"),
      std::string::npos)
      << bad.err;
  const PlanRun none = runCommand(GPA_EVAL_EXE, "experiment");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find("experiment: which one?"), std::string::npos) << none.err;
}

}  // namespace
}  // namespace gpa::test
