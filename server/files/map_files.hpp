// Map and depth files on disk: 16-bit depth PNGs (millimetres, 0 = no return), point clouds
// (PCD, through PCL) and OctoMap binary trees (.bt). Every failure throws InputError naming the
// file and what is wrong with it. OpenCV, PCL and OctoMap stay inside map_files.cpp.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "planner/geometry/depth_image.hpp"
#include "planner/map/global/global_map.hpp"
#include "server/files/input_error.hpp"

namespace gpa::server {

// Reads a single-channel 16-bit PNG in millimetres into metres. expected_width/height > 0 are
// checked ("... is 320 x 240, the camera is 640 x 480").
geometry::DepthImage readDepthPng(const std::string& path, int expected_width = 0,
                                  int expected_height = 0);
// Writes metres as a 16-bit PNG in millimetres (rounded; beyond 65.535 m and invalid -> 0).
void writeDepthPng(const std::string& path, const geometry::DepthImage& depth);

// Points of a PCD file (any PCL point type with x, y, z; non-finite points dropped).
std::vector<Eigen::Vector3f> readPointCloudPcd(const std::string& path);
void writePointCloudPcd(const std::string& path, const std::vector<Eigen::Vector3f>& points);

map::GlobalMap readOctreeBt(const std::string& path);
void writeOctreeBt(const std::string& path, const map::GlobalMap& map);

}  // namespace gpa::server
