// Map and depth files, as glue around the libraries that own the formats: OpenCV's imgcodecs for
// 16-bit PNGs, PCL's PCD reader and writer, OctoMap's .bt through GlobalMap. What is ours is the
// checking and the messages: every failure is an InputError that begins with the path.
#include "server/files/map_files.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <system_error>

namespace gpa::server {

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw InputError(path + ": " + what);
}

// "cannot read: no such file" and the like, before a library's reader says only "failed".
void checkReadable(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(status)) fail(path, "cannot read: no such file");
  if (std::filesystem::is_directory(status)) fail(path, "cannot read: is a directory");
  std::ifstream probe(path, std::ios::binary);
  if (!probe) fail(path, "cannot read: cannot open the file");
}

std::string describeMat(const cv::Mat& m) {
  std::string depth;
  switch (m.depth()) {
    case CV_8U:
      depth = "8-bit";
      break;
    case CV_8S:
      depth = "8-bit signed";
      break;
    case CV_16U:
      depth = "16-bit";
      break;
    case CV_16S:
      depth = "16-bit signed";
      break;
    case CV_32S:
      depth = "32-bit integer";
      break;
    case CV_32F:
      depth = "32-bit float";
      break;
    case CV_64F:
      depth = "64-bit float";
      break;
    default:
      depth = "depth " + std::to_string(m.depth());
      break;
  }
  return depth + " " + std::to_string(m.channels()) + "-channel";
}

}  // namespace

geometry::DepthImage readDepthPng(const std::string& path, int expected_width,
                                  int expected_height) {
  checkReadable(path);
  cv::Mat image;
  try {
    image = cv::imread(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    fail(path, std::string("cannot read: ") + e.what());
  }
  if (image.empty()) fail(path, "cannot read: not an image OpenCV can decode");
  if (image.type() != CV_16UC1)
    fail(path, "expected a single-channel 16-bit PNG in millimetres, got " + describeMat(image));
  if (expected_width > 0 && expected_height > 0 &&
      (image.cols != expected_width || image.rows != expected_height))
    fail(path, "is " + std::to_string(image.cols) + " x " + std::to_string(image.rows) +
                   ", the camera is " + std::to_string(expected_width) + " x " +
                   std::to_string(expected_height));
  geometry::DepthImage depth(image.cols, image.rows);
  for (int v = 0; v < image.rows; ++v) {
    const auto* row = image.ptr<std::uint16_t>(v);
    for (int u = 0; u < image.cols; ++u) depth.at(u, v) = static_cast<float>(row[u]) * 0.001f;
  }
  return depth;
}

void writeDepthPng(const std::string& path, const geometry::DepthImage& depth) {
  if (depth.width <= 0 || depth.height <= 0 ||
      depth.depth.size() !=
          static_cast<std::size_t>(depth.width) * static_cast<std::size_t>(depth.height))
    fail(path, "cannot write: the depth image is " + std::to_string(depth.width) + " x " +
                   std::to_string(depth.height) + " but holds " +
                   std::to_string(depth.depth.size()) + " values");
  cv::Mat image(depth.height, depth.width, CV_16UC1);
  for (int v = 0; v < depth.height; ++v) {
    auto* row = image.ptr<std::uint16_t>(v);
    for (int u = 0; u < depth.width; ++u) {
      const double mm = std::round(static_cast<double>(depth.at(u, v)) * 1000.0);
      row[u] = (std::isfinite(mm) && mm > 0.0 && mm <= 65535.0) ? static_cast<std::uint16_t>(mm)
                                                                : std::uint16_t{0};
    }
  }
  // Encoded as PNG whatever the file name says (cv::imwrite would choose the format by extension).
  std::vector<unsigned char> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) fail(path, "cannot write: PNG encoding failed");
  } catch (const cv::Exception& e) {
    fail(path, std::string("cannot write: ") + e.what());
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, "cannot write: cannot open the file");
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) fail(path, "cannot write: write failed");
}

VoxelStates voxelStates(const std::vector<Eigen::Vector3i>& free,
                        const std::vector<Eigen::Vector3i>& occupied, double resolution) {
  VoxelStates v;
  v.box.resolution = resolution;
  if (free.empty() && occupied.empty()) return v;
  Eigen::Vector3i lo = (free.empty() ? occupied : free).front(), hi = lo;
  for (const auto* list : {&free, &occupied})
    for (const Eigen::Vector3i& i : *list) {
      lo = lo.cwiseMin(i);
      hi = hi.cwiseMax(i);
    }
  v.box.min_index = lo;
  v.box.size = hi - lo + Eigen::Vector3i::Ones();
  v.states.assign(v.box.count(), 0);
  for (const Eigen::Vector3i& i : free) v.states[v.box.linear(i - lo)] = 1;
  for (const Eigen::Vector3i& i : occupied) v.states[v.box.linear(i - lo)] = 2;
  return v;
}

void voxelLists(const VoxelStates& v, std::vector<Eigen::Vector3i>& free,
                std::vector<Eigen::Vector3i>& occupied) {
  free.clear();
  occupied.clear();
  std::size_t k = 0;
  for (int z = 0; z < v.box.size.z(); ++z)
    for (int y = 0; y < v.box.size.y(); ++y)
      for (int x = 0; x < v.box.size.x(); ++x, ++k) {
        if (v.states[k] == 1) free.push_back(v.box.min_index + Eigen::Vector3i(x, y, z));
        if (v.states[k] == 2) occupied.push_back(v.box.min_index + Eigen::Vector3i(x, y, z));
      }
}

void writeVoxelStates(const std::string& path, const VoxelStates& v) {
  if (v.states.size() != v.box.count())
    fail(path, "cannot write: " + std::to_string(v.states.size()) + " states for a box of " +
                   std::to_string(v.box.count()) + " voxels");
  gzFile f = gzopen(path.c_str(), "wb9");
  if (!f) fail(path, "cannot write: cannot open the file");
  const bool written =
      v.states.empty() || gzwrite(f, v.states.data(), static_cast<unsigned>(v.states.size())) ==
                              static_cast<int>(v.states.size());
  if (gzclose(f) != Z_OK || !written) fail(path, "cannot write: the gzip stream failed");
}

VoxelStates readVoxelStates(const std::string& path, const map::VoxelBox& box) {
  if ((box.size.array() < 0).any() || box.count() > (std::size_t{1} << 30))
    fail(path, "the box of " + std::to_string(box.size.x()) + " x " + std::to_string(box.size.y()) +
                   " x " + std::to_string(box.size.z()) + " voxels is not a grid's");
  checkReadable(path);
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) fail(path, "cannot read: cannot open the file");
  VoxelStates v;
  v.box = box;
  v.states.resize(box.count() + 1);  // one more: a longer file is caught
  const int got =
      v.states.empty() ? 0 : gzread(f, v.states.data(), static_cast<unsigned>(v.states.size()));
  int error = Z_OK;
  const char* message = gzerror(f, &error);
  const std::string why = (got < 0 || (error != Z_OK && error != Z_STREAM_END)) ? message : "";
  gzclose(f);
  if (!why.empty()) fail(path, "not a gzip file of voxel states: " + why);
  if (static_cast<std::size_t>(got) != box.count())
    fail(path,
         "holds " + std::string(static_cast<std::size_t>(got) > box.count() ? "more than " : "") +
             std::to_string(std::min<std::size_t>(static_cast<std::size_t>(got), box.count())) +
             " voxel states, the box has " + std::to_string(box.count()));
  v.states.resize(box.count());
  for (std::size_t k = 0; k < v.states.size(); ++k)
    if (v.states[k] > 2)
      fail(path, "voxel " + std::to_string(k) + " has state " + std::to_string(v.states[k]) +
                     " (0 unknown, 1 free, 2 occupied)");
  return v;
}

std::vector<Eigen::Vector3f> readPointCloudPcd(const std::string& path) {
  checkReadable(path);
  // The header first: a file without x, y, z must be an error rather than points at the origin
  // (what pcl::fromPCLPointCloud2 makes of missing fields), and PCL 1.13.0's read() crashes on a
  // header without fields (PCL issue #5854, fixed in 1.14). Then the whole file as
  // PCLPointCloud2, converted to PointXYZ (what pcl::io::loadPCDFile<PointXYZ> does).
  pcl::PCLPointCloud2 blob;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  try {
    pcl::PCDReader reader;
    if (reader.readHeader(path, blob) < 0)
      fail(path, "cannot read: not a valid PCD file (bad header)");
    for (const char* name : {"x", "y", "z"}) {
      const int index = pcl::getFieldIndex(blob, name);
      if (index < 0)
        fail(path, std::string("cannot read: not a valid PCD file (no '") + name + "' field)");
      // PointXYZ's fields are float; pcl::fromPCLPointCloud2 leaves fields of another type at 0.
      const pcl::PCLPointField& field = blob.fields[static_cast<std::size_t>(index)];
      if (field.datatype != pcl::PCLPointField::FLOAT32 || field.count != 1)
        fail(path, std::string("cannot read: the PCD field '") + name +
                       "' is not a single 32-bit float (TYPE F, SIZE 4)");
    }
    blob = pcl::PCLPointCloud2();
    if (reader.read(path, blob) < 0) fail(path, "cannot read: not a valid PCD file");
    // PCL 1.13's fromPCLPointCloud2 indexes element 0 of an empty cloud: skip it when empty.
    if (static_cast<std::size_t>(blob.width) * blob.height > 0)
      pcl::fromPCLPointCloud2(blob, cloud);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, std::string("cannot read: not a valid PCD file (") + e.what() + ")");
  }
  std::vector<Eigen::Vector3f> points;
  points.reserve(cloud.size());
  for (const pcl::PointXYZ& p : cloud.points)
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      points.emplace_back(p.x, p.y, p.z);
  return points;
}

void writePointCloudPcd(const std::string& path, const std::vector<Eigen::Vector3f>& points) {
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(points.size());
  for (const Eigen::Vector3f& p : points) cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  cloud.is_dense = true;
  for (const Eigen::Vector3f& p : points)
    if (!p.allFinite()) cloud.is_dense = false;
  try {
    if (pcl::io::savePCDFileBinary(path, cloud) < 0) fail(path, "cannot write the PCD file");
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    fail(path, std::string("cannot write the PCD file (") + e.what() + ")");
  }
}

map::GlobalMap readOctreeBt(const std::string& path) {
  checkReadable(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot read: cannot open the file");
  try {
    return map::GlobalMap::readBinary(in);
  } catch (const std::runtime_error& e) {
    fail(path, e.what());
  }
}

void writeOctreeBt(const std::string& path, const map::GlobalMap& map) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, "cannot write: cannot open the file");
  try {
    map.writeBinary(out);
  } catch (const std::runtime_error& e) {
    fail(path, std::string("cannot write: ") + e.what());
  }
  out.close();
  if (!out) fail(path, "cannot write: write failed");
}

}  // namespace gpa::server
