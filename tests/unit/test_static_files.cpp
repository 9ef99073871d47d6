// Static files of the console (server/onboard/api/static_files.hpp): a web root made for the test,
// beside a secret file and a symlink out of it; every way out of the root (.., its escapes, a
// symlink) refused, malformed targets refused as such, and the MIME types by extension.
#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "server/onboard/api/static_files.hpp"

namespace gpa::api {
namespace {

namespace fs = std::filesystem;

class StaticFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() /
            ("gpa_static_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::remove_all(base_);
    root_ = base_ / "web";
    fs::create_directories(root_ / "sub" / "dir");
    write(root_ / "index.html", "<!doctype html>");
    write(root_ / "app.js", "export {}");
    write(root_ / "sub" / "dir" / "x.css", "body{}");
    write(base_ / "secret.txt", "key");
    fs::create_directory_symlink(base_, root_ / "link");
  }
  void TearDown() override { fs::remove_all(base_); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

  fs::path base_, root_;
};

TEST_F(StaticFiles, ResolvesFilesInsideTheRoot) {
  const fs::path root = fs::canonical(root_);
  StaticFile f = resolveStaticFile(root_, "/");
  EXPECT_EQ(f.status, 200) << f.error;
  EXPECT_EQ(f.path, root / "index.html");
  EXPECT_EQ(resolveStaticFile(root_, "/app.js?v=3#x").path, root / "app.js");
  EXPECT_EQ(resolveStaticFile(root_, "/sub/dir/x.css").path, root / "sub" / "dir" / "x.css");
  EXPECT_EQ(resolveStaticFile(root_, "/sub%2Fdir/x%2ecss").path, root / "sub" / "dir" / "x.css");
}

TEST_F(StaticFiles, RefusesEveryWayOutAndMalformedTargets) {
  const struct {
    const char* target;
    int status;
    const char* error;
  } cases[] = {
      {"/../secret.txt", 403, "\"..\" in the target"},
      {"/%2e%2e/secret.txt", 403, "\"..\" in the target"},
      {"/sub/../app.js", 403, "\"..\" in the target"},
      {"/sub/..", 403, "\"..\" in the target"},
      {"/link/secret.txt", 403, "outside the web root"},
      {"/a%00b", 400, "NUL byte in the target"},
      {"/a%zz", 400, "bad percent escape in the target"},
      {"/a%4", 400, "bad percent escape in the target"},
      {"/a\\b", 400, "backslash in the target"},
      {"app.js", 400, "target must start with /"},
      {"", 400, "target must start with /"},
      {"/missing.js", 404, "no file /missing.js"},
      {"/sub", 404, "no file /sub"},
      {"/sub/dir/", 404, "no file /sub/dir/index.html"},
  };
  for (const auto& c : cases) {
    const StaticFile f = resolveStaticFile(root_, c.target);
    EXPECT_EQ(f.status, c.status) << c.target;
    EXPECT_EQ(f.error, c.error) << c.target;
    EXPECT_TRUE(f.path.empty()) << c.target;
  }
  EXPECT_EQ(resolveStaticFile(base_ / "nowhere", "/").status, 404);
}

TEST(MimeType, ByExtension) {
  EXPECT_EQ(mimeType("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(mimeType("a/b/app.MJS"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mimeType("x.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(mimeType("s.css"), "text/css; charset=utf-8");
  EXPECT_EQ(mimeType("schema.json"), "application/json");
  EXPECT_EQ(mimeType("icon.svg"), "image/svg+xml");
  EXPECT_EQ(mimeType("f.png"), "image/png");
  EXPECT_EQ(mimeType("f.jpeg"), "image/jpeg");
  EXPECT_EQ(mimeType("m.wasm"), "application/wasm");
  EXPECT_EQ(mimeType("noext"), "application/octet-stream");
  EXPECT_EQ(mimeType("x.exe"), "application/octet-stream");
}

}  // namespace
}  // namespace gpa::api
