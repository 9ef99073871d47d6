// gpa-server's experiments service and /experiments/file (server/onboard/app/experiment_results),
// in process on an ephemeral loopback port, on what gpa-eval itself writes: two smoke runs of
// `gpa-eval experiment` (short trials, two seeds) into the experiments folder, beside a folder
// whose data.json is broken and one without any. The service lists the two runs newest first with
// their metrics (the per-trial values left out) and plots, the broken one with an error naming
// it, not the other; the route serves each plot and data.json byte for byte with its type and
// refuses names that are not the listed folders' files; a missing folder lists nothing.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "server/onboard/app/gpa_app.hpp"
#include "tests/common/foxglove_client.hpp"

namespace gpa::app {
namespace {

using nlohmann::json;
using test::FoxgloveClient;
namespace fs = std::filesystem;

fs::path freshDir(const std::string& name) {
  const auto d = fs::temp_directory_path() /
                 ("gpa_app_experiments_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class ExperimentsApiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(freshDir("runs"));
    // Two real runs, the second written after the first (the list is newest first).
    for (const char* name : {"visibility", "racing"}) {
      const std::string command = std::string(GPA_EVAL_EXE) + " experiment " + name +
                                  " --seeds 2 --time-limit 4 --jobs 2 --quiet --out " +
                                  (*dir_ / (std::string(name) + "-smoke")).string() + " > " +
                                  (*dir_ / "log.txt").string() + " 2>&1";
      ASSERT_EQ(std::system(command.c_str()), 0) << readFile(*dir_ / "log.txt");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    fs::create_directories(*dir_ / "broken");
    std::ofstream(*dir_ / "broken" / "data.json") << "{\"experiment\": \"maze\", \"metrics\": [";
    fs::create_directories(*dir_ / "notes");
    std::ofstream(*dir_ / "notes" / "readme.txt") << "not an experiment";
    fs::create_directories(*dir_ / "broken" / "sub");
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  void SetUp() override {
    GpaAppConfig c;
    c.api.port = 0;
    c.api.web_root = freshDir("web");
    std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
    c.scenario = "racing";
    c.results_dir = freshDir("results");
    c.experiments_dir = *dir_;
    app_.emplace(c);
    app_->start();
  }
  void TearDown() override { app_->stop(); }

  static fs::path* dir_;
  std::optional<GpaApp> app_;
};
fs::path* ExperimentsApiTest::dir_ = nullptr;

TEST_F(ExperimentsApiTest, ListsEveryRunNewestFirstWithItsMetricsAndPlots) {
  FoxgloveClient c(app_->port());
  const auto r = c.call("experiments");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.response["dir"], dir_->string());
  const json& list = r.response["experiments"];
  ASSERT_EQ(list.size(), 3u) << list.dump(1);
  // The broken folder's data.json is newest; then racing, then visibility; "notes" is not one.
  EXPECT_EQ(list[0]["name"], "broken");
  EXPECT_NE(list[0]["error"].get<std::string>().find("broken/data.json: "), std::string::npos)
      << list[0];
  EXPECT_EQ(list[1]["name"], "racing-smoke");
  EXPECT_EQ(list[2]["name"], "visibility-smoke");
  for (const json& e : {list[1], list[2]}) {
    const std::string name = e["name"];
    const json data = json::parse(readFile(*dir_ / name / "data.json"));
    EXPECT_EQ(e["experiment"], data["experiment"]);
    EXPECT_EQ(e["title"], data["title"]);
    EXPECT_EQ(e["seeds"], 2);
    EXPECT_EQ(e["time_limit_s"], 4.0);
    EXPECT_EQ(e["budget"], data["operator_config"]["budget"]);
    ASSERT_EQ(e["arms"].size(), data["arms"].size());
    for (std::size_t k = 0; k < data["arms"].size(); ++k) {
      EXPECT_EQ(e["arms"][k]["label"], data["arms"][k]["label"]);
      EXPECT_EQ(e["arms"][k]["trials"], 2);
    }
    // Every metric as written, less the per-trial values.
    ASSERT_EQ(e["metrics"].size(), data["metrics"].size());
    for (std::size_t m = 0; m < data["metrics"].size(); ++m) {
      json expected = data["metrics"][m];
      for (json& arm : expected["arms"]) arm.erase("values");
      EXPECT_EQ(e["metrics"][m], expected) << name << " metric " << m;
    }
    // The plots are the folder's .svg files, each with its URL.
    std::set<std::string> svgs, listed;
    for (const auto& f : fs::directory_iterator(*dir_ / name))
      if (f.path().extension() == ".svg") svgs.insert(f.path().filename().string());
    for (const json& p : e["plots"]) {
      listed.insert(p["file"].get<std::string>());
      EXPECT_EQ(p["url"],
                "/experiments/file?name=" + name + "&file=" + p["file"].get<std::string>());
    }
    EXPECT_FALSE(svgs.empty());
    EXPECT_EQ(listed, svgs);
    EXPECT_EQ(e["data_url"], "/experiments/file?name=" + name + "&file=data.json");
  }
}

TEST_F(ExperimentsApiTest, ServesThePlotsAndTheDataAndNothingElse) {
  const fs::path folder = *dir_ / "racing-smoke";
  for (const auto& f : fs::directory_iterator(folder)) {
    const std::string file = f.path().filename().string();
    const auto http =
        test::httpGet(app_->port(), "/experiments/file?name=racing-smoke&file=" + file);
    ASSERT_EQ(http.result_int(), 200) << file;
    EXPECT_EQ(http[boost::beast::http::field::content_type],
              file == "data.json" ? "application/json; charset=utf-8" : "image/svg+xml");
    EXPECT_EQ(http.body(), readFile(f.path())) << file;
  }
  for (const std::string target :
       {"/experiments/file?name=..&file=data.json",
        "/experiments/file?name=racing-smoke&file=..%2Fvisibility-smoke%2Fdata.json",
        "/experiments/file?name=notes&file=readme.txt",
        "/experiments/file?name=racing-smoke&file=nothing.svg",
        "/experiments/file?name=nobody&file=data.json",
        "/experiments/file?name=.&file=data.json"}) {
    const auto http = test::httpGet(app_->port(), target);
    EXPECT_EQ(http.result_int(), 404) << target;
    EXPECT_NE(http.body().find("no file"), std::string::npos) << http.body();
  }
  const auto bad = test::httpGet(app_->port(), "/experiments/file?name=racing-smoke");
  EXPECT_EQ(bad.result_int(), 400);
  EXPECT_EQ(bad.body(),
            "expected ?name=FOLDER&file=F (an experiment the experiments service lists)\n");
}

TEST(ExperimentsApi, AMissingFolderListsNothing) {
  GpaAppConfig c;
  c.api.port = 0;
  c.api.web_root = freshDir("web-missing");
  std::ofstream(c.api.web_root / "index.html") << "<!doctype html><title>console</title>";
  c.results_dir = freshDir("results-missing");
  GpaApp app(c);
  app.start();
  FoxgloveClient client(app.port());
  const auto r = client.call("experiments");
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.response["experiments"], json::array());
  EXPECT_EQ(r.response["dir"], (c.results_dir / "experiments").string());
  EXPECT_EQ(r.response["message"], "0 experiments in " + (c.results_dir / "experiments").string());
  app.stop();
}

}  // namespace
}  // namespace gpa::app
