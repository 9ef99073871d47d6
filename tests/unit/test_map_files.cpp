// Map and depth files: 16-bit depth PNGs checked against OpenCV reading and writing them directly,
// PCD files against a hand-written ASCII file of the format, .bt files round trip; and every
// bad file gives an InputError that names the file and says what is wrong. Voxel state files
// against GNU gzip packing and unpacking them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <string>

#include "server/files/map_files.hpp"

using Eigen::Vector3d;
using Eigen::Vector3f;
using gpa::geometry::DepthImage;
using gpa::server::InputError;
namespace fs = std::filesystem;

namespace {

class MapFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("gpa_test_map_files_" + std::to_string(rd()) + std::to_string(rd()));
    ASSERT_TRUE(fs::create_directory(dir_));
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void writeText(const std::string& p, const std::string& text) const {
    std::ofstream out(p, std::ios::binary);
    out << text;
  }

  fs::path dir_;
};

// Runs f, expects an InputError whose message begins with the path and contains `reason`.
template <typename F>
void expectInputError(F&& f, const std::string& file, const std::string& reason) {
  try {
    f();
    ADD_FAILURE() << "no InputError for " << file << " (" << reason << ")";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(file, 0), 0u) << what;
    EXPECT_NE(what.find(reason), std::string::npos) << what;
  }
}

}  // namespace

TEST_F(MapFiles, DepthPngRoundTripInMillimetres) {
  DepthImage depth(4, 3);
  const float nan = std::numeric_limits<float>::quiet_NaN(),
              inf = std::numeric_limits<float>::infinity();
  // Metres in; the millimetres OpenCV must find in the file.
  const float in[12] = {0.0f,  1.234f, 65.535f, 0.0012f, nan,     -1.0f,
                        70.0f, inf,    4.5f,    0.0996f, 2.0004f, 0.0004f};
  const std::uint16_t mm[12] = {0, 1234, 65535, 1, 0, 0, 0, 0, 4500, 100, 2000, 0};
  for (int i = 0; i < 12; ++i) depth.at(i % 4, i / 4) = in[i];
  const std::string file = path("depth.png");
  gpa::server::writeDepthPng(file, depth);

  // OpenCV's own reading of the file: a single-channel 16-bit image with those millimetres.
  const cv::Mat raw = cv::imread(file, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(raw.type(), CV_16UC1);
  ASSERT_EQ(raw.cols, 4);
  ASSERT_EQ(raw.rows, 3);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(raw.at<std::uint16_t>(i / 4, i % 4), mm[i]) << i;
  std::ifstream png(file, std::ios::binary);
  char signature[8] = {};
  png.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");

  const DepthImage back = gpa::server::readDepthPng(file, 4, 3);
  ASSERT_EQ(back.width, 4);
  ASSERT_EQ(back.height, 3);
  for (int i = 0; i < 12; ++i)
    EXPECT_FLOAT_EQ(back.at(i % 4, i / 4), static_cast<float>(mm[i] / 1000.0)) << i;
}

TEST_F(MapFiles, DepthPngWrittenByOpenCvIsReadInMetres) {
  cv::Mat image(48, 64, CV_16UC1);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      image.at<std::uint16_t>(v, u) = static_cast<std::uint16_t>((u * 997 + v * 131) % 65536);
  const std::string file = path("opencv.png");
  ASSERT_TRUE(cv::imwrite(file, image));
  const DepthImage depth = gpa::server::readDepthPng(file);  // no expected size: any size
  ASSERT_EQ(depth.width, 64);
  ASSERT_EQ(depth.height, 48);
  for (int v = 0; v < image.rows; ++v)
    for (int u = 0; u < image.cols; ++u)
      ASSERT_FLOAT_EQ(depth.at(u, v), static_cast<float>(image.at<std::uint16_t>(v, u) / 1000.0))
          << u << " " << v;
}

TEST_F(MapFiles, BadDepthPngsNameTheFileAndTheReason) {
  const std::string missing = path("missing.png");
  expectInputError([&] { gpa::server::readDepthPng(missing); }, missing, "cannot read");

  const std::string eight = path("eight_bit.png");
  ASSERT_TRUE(cv::imwrite(eight, cv::Mat(8, 8, CV_8UC1, cv::Scalar(7))));
  expectInputError([&] { gpa::server::readDepthPng(eight); }, eight,
                   "expected a single-channel 16-bit PNG in millimetres, got 8-bit 1-channel");

  const std::string color = path("color.png");
  ASSERT_TRUE(cv::imwrite(color, cv::Mat(8, 8, CV_16UC3, cv::Scalar(1000, 2000, 3000))));
  expectInputError([&] { gpa::server::readDepthPng(color); }, color,
                   "expected a single-channel 16-bit PNG in millimetres, got 16-bit 3-channel");

  const std::string small = path("small.png");
  ASSERT_TRUE(cv::imwrite(small, cv::Mat(240, 320, CV_16UC1, cv::Scalar(1500))));
  expectInputError([&] { gpa::server::readDepthPng(small, 640, 480); }, small,
                   "is 320 x 240, the camera is 640 x 480");
  EXPECT_EQ(gpa::server::readDepthPng(small, 320, 240).width, 320);  // the right size passes

  const std::string garbage = path("garbage.png");
  writeText(garbage, "this is not a PNG");
  expectInputError([&] { gpa::server::readDepthPng(garbage); }, garbage, "cannot read");

  expectInputError([&] { gpa::server::readDepthPng(dir_.string()); }, dir_.string(), "cannot read");
  const std::string nowhere = path("no/such/dir/out.png");
  expectInputError([&] { gpa::server::writeDepthPng(nowhere, DepthImage(2, 2)); }, nowhere,
                   "cannot write");
}

TEST_F(MapFiles, PcdRoundTripDropsNonFinitePoints) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  std::vector<Vector3f> points;
  for (int i = 0; i < 500; ++i) points.emplace_back(u(rng), u(rng), u(rng));
  std::vector<Vector3f> with_nan = points;
  with_nan.insert(with_nan.begin() + 17,
                  Vector3f(std::numeric_limits<float>::quiet_NaN(), 1.0f, 2.0f));
  with_nan.insert(with_nan.begin() + 300,
                  Vector3f(1.0f, std::numeric_limits<float>::infinity(), 2.0f));
  const std::string file = path("cloud.pcd");
  gpa::server::writePointCloudPcd(file, with_nan);
  std::ifstream in(file, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_NE(text.find("DATA binary"), std::string::npos);
  const std::vector<Vector3f> back = gpa::server::readPointCloudPcd(file);
  ASSERT_EQ(back.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    EXPECT_EQ(back[i], points[i]) << i;  // binary: bit-exact

  const std::string empty = path("empty.pcd");
  gpa::server::writePointCloudPcd(empty, {});
  EXPECT_TRUE(gpa::server::readPointCloudPcd(empty).empty());
}

TEST_F(MapFiles, PcdOfTheFormatWithOtherFieldsIsRead) {
  // A hand-written ASCII PCD (v0.7) with an extra field and a NaN point, as another tool writes it.
  const std::string file = path("hand.pcd");
  writeText(file,
            "# .PCD v0.7 - Point Cloud Data file format\n"
            "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
            "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
            "1.5 -2.25 3 0.5\nnan nan nan 1\n-0.125 4 8.75 2\n");
  const std::vector<Vector3f> points = gpa::server::readPointCloudPcd(file);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0], Vector3f(1.5f, -2.25f, 3.0f));
  EXPECT_EQ(points[1], Vector3f(-0.125f, 4.0f, 8.75f));
}

TEST_F(MapFiles, BadPcdsNameTheFileAndTheReason) {
  const std::string missing = path("missing.pcd");
  expectInputError([&] { gpa::server::readPointCloudPcd(missing); }, missing,
                   "cannot read: no such file");
  const std::string garbage = path("garbage.pcd");
  writeText(garbage, "hello\nthis is not\na point cloud\n");
  expectInputError([&] { gpa::server::readPointCloudPcd(garbage); }, garbage,
                   "not a valid PCD file");
  const std::string truncated = path("truncated.pcd");
  writeText(truncated,
            "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1000\nHEIGHT 1\n"
            "POINTS 1000\nDATA binary\n0123456789");
  expectInputError([&] { gpa::server::readPointCloudPcd(truncated); }, truncated,
                   "not a valid PCD file");
  const std::string no_xyz = path("no_xyz.pcd");
  writeText(no_xyz,
            "VERSION 0.7\nFIELDS intensity\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 2\nHEIGHT 1\nPOINTS "
            "2\nDATA ascii\n1\n2\n");
  expectInputError([&] { gpa::server::readPointCloudPcd(no_xyz); }, no_xyz,
                   "not a valid PCD file (no 'x' field)");
  const std::string doubles = path("doubles.pcd");
  writeText(doubles,
            "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT "
            "1\nPOINTS 1\nDATA ascii\n1 2 3\n");
  expectInputError([&] { gpa::server::readPointCloudPcd(doubles); }, doubles,
                   "is not a single 32-bit float");
  const std::string empty = path("empty_file.pcd");
  writeText(empty, "");
  expectInputError([&] { gpa::server::readPointCloudPcd(empty); }, empty, "not a valid PCD file");
  const std::string nowhere = path("no/such/dir/out.pcd");
  expectInputError([&] { gpa::server::writePointCloudPcd(nowhere, {Vector3f(1, 2, 3)}); }, nowhere,
                   "cannot write");
}

TEST_F(MapFiles, OctreeBtRoundTrip) {
  gpa::map::GlobalMap map;
  std::vector<Vector3f> wall;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 30; ++j)
      wall.emplace_back(3.05f, -2.0f + 0.1f * i + 0.03f, -1.5f + 0.1f * j + 0.02f);
  map.insertScan(wall, Vector3d::Zero());
  map.insertOccupied({Vector3f(-5.0f, 7.0f, 1.0f)});
  ASSERT_EQ(map.occupiedCount(), 1201u);
  const std::string file = path("map.bt");
  gpa::server::writeOctreeBt(file, map);
  const gpa::map::GlobalMap back = gpa::server::readOctreeBt(file);
  EXPECT_DOUBLE_EQ(back.resolution(), 0.1);
  EXPECT_EQ(back.occupiedCount(), 1201u);
  for (const Vector3f& p : wall) EXPECT_TRUE(back.isOccupied(p.cast<double>())) << p.transpose();
  EXPECT_TRUE(back.isOccupied(Vector3d(-5.0, 7.0, 1.0)));
  EXPECT_FALSE(back.isOccupied(Vector3d(1.5, 0.0, 0.0)));  // free along the rays
  EXPECT_FALSE(back.isOccupied(Vector3d(3.5, 0.0, 0.0)));  // behind the wall
}

TEST_F(MapFiles, BadBtFilesNameTheFileAndTheReason) {
  const std::string missing = path("missing.bt");
  expectInputError([&] { gpa::server::readOctreeBt(missing); }, missing,
                   "cannot read: no such file");
  const std::string garbage = path("garbage.bt");
  writeText(garbage, "not an octree\n");
  expectInputError([&] { gpa::server::readOctreeBt(garbage); }, garbage,
                   "not an OctoMap binary tree");
  const std::string nowhere = path("no/such/dir/out.bt");
  expectInputError([&] { gpa::server::writeOctreeBt(nowhere, gpa::map::GlobalMap()); }, nowhere,
                   "cannot write");
}

// Voxel states: what GNU gzip (/usr/bin/gzip, not zlib's reader) unpacks is the box's states laid
// out by hand, x fastest; a file GNU gzip packed from hand-laid bytes reads back as those voxels.
namespace {

std::string gnuGzip(const std::string& args) {
  std::string out;
  FILE* p = ::popen(("gzip " + args).c_str(), "r");
  if (!p) return out;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, p)) > 0;) out.append(buffer, n);
  ::pclose(p);
  return out;
}

}  // namespace

TEST_F(MapFiles, VoxelStatesAreTheBoxXFastestInGzip) {
  using Eigen::Vector3i;
  const std::vector<Vector3i> free = {{-1, 0, 0}, {1, 2, 3}}, occupied = {{0, 0, 0}, {1, 0, 1}};
  const gpa::server::VoxelStates v = gpa::server::voxelStates(free, occupied, 0.1);
  EXPECT_EQ(v.box.min_index, Vector3i(-1, 0, 0));
  EXPECT_EQ(v.box.size, Vector3i(3, 3, 4));
  const std::string file = path("grid-voxels.gz");
  gpa::server::writeVoxelStates(file, v);
  std::string expected(36, '\0');     // index x + 3 (y + 3 z), from the box's minimum corner
  expected[0] = 1;                    // (-1, 0, 0)
  expected[1] = 2;                    // (0, 0, 0)
  expected[2 + 3 * (0 + 3 * 1)] = 2;  // (1, 0, 1)
  expected[2 + 3 * (2 + 3 * 3)] = 1;  // (1, 2, 3)
  EXPECT_EQ(gnuGzip("-dc '" + file + "'"), expected);

  std::vector<Vector3i> back_free, back_occupied;
  gpa::server::voxelLists(gpa::server::readVoxelStates(file, v.box), back_free, back_occupied);
  EXPECT_EQ(back_free, free);
  EXPECT_EQ(back_occupied, occupied);

  // Packed by GNU gzip: a 2 x 1 x 2 box at (5, -3, 7), one free voxel and one occupied.
  const std::string raw = path("raw");
  writeText(raw, std::string("\x00\x01\x00\x02", 4));
  const std::string packed = path("packed.gz");
  writeText(packed, gnuGzip("-c '" + raw + "'"));
  gpa::map::VoxelBox box;
  box.min_index = Vector3i(5, -3, 7);
  box.size = Vector3i(2, 1, 2);
  gpa::server::voxelLists(gpa::server::readVoxelStates(packed, box), back_free, back_occupied);
  EXPECT_EQ(back_free, std::vector<Vector3i>{Vector3i(6, -3, 7)});
  EXPECT_EQ(back_occupied, std::vector<Vector3i>{Vector3i(6, -3, 8)});

  const gpa::server::VoxelStates none = gpa::server::voxelStates({}, {}, 0.1);  // an empty grid
  EXPECT_EQ(none.box.count(), 0u);
  gpa::server::writeVoxelStates(path("none.gz"), none);
  EXPECT_TRUE(gpa::server::readVoxelStates(path("none.gz"), none.box).states.empty());
}

TEST_F(MapFiles, BadVoxelStateFilesNameTheFileAndTheReason) {
  gpa::map::VoxelBox box;
  box.size = Eigen::Vector3i(2, 2, 2);
  auto pack = [&](const std::string& name, const std::string& bytes) {
    writeText(path(name + ".raw"), bytes);
    writeText(path(name), gnuGzip("-c '" + path(name + ".raw") + "'"));
    return path(name);
  };
  const std::string missing = path("missing.gz");
  expectInputError([&] { gpa::server::readVoxelStates(missing, box); }, missing, "cannot read");
  const std::string short_file = pack("short.gz", std::string(7, '\1'));
  expectInputError([&] { gpa::server::readVoxelStates(short_file, box); }, short_file,
                   "holds 7 voxel states, the box has 8");
  const std::string long_file = pack("long.gz", std::string(9, '\1'));
  expectInputError([&] { gpa::server::readVoxelStates(long_file, box); }, long_file,
                   "holds more than 8 voxel states, the box has 8");
  const std::string bad_state = pack("bad.gz", std::string("\0\1\2\0\0\3\0\0", 8));
  expectInputError([&] { gpa::server::readVoxelStates(bad_state, box); }, bad_state,
                   "voxel 5 has state 3 (0 unknown, 1 free, 2 occupied)");
  const std::string whole = pack("whole.gz", std::string(8, '\1'));
  std::string bytes = gnuGzip("-c '" + path("whole.gz.raw") + "'");
  bytes.resize(bytes.size() - 6);  // the stream cut short
  const std::string cut = path("cut.gz");
  writeText(cut, bytes);
  expectInputError([&] { gpa::server::readVoxelStates(cut, box); }, cut,
                   "not a gzip file of voxel states");
  gpa::map::VoxelBox negative = box;
  negative.size.y() = -1;
  expectInputError([&] { gpa::server::readVoxelStates(whole, negative); }, whole,
                   "is not a grid's");
  const std::string nowhere = path("no/such/dir/out.gz");
  expectInputError(
      [&] { gpa::server::writeVoxelStates(nowhere, gpa::server::voxelStates({}, {}, 0.1)); },
      nowhere, "cannot write");
}
