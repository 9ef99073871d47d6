// Map and depth files on disk: 16-bit depth PNGs (millimetres, 0 = no return), point clouds
// (PCD, through PCL), OctoMap binary trees (.bt) and gzip files of voxel states. Every failure
// throws InputError naming the file and what is wrong with it. OpenCV, PCL, OctoMap and zlib stay
// inside map_files.cpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "planner/geometry/depth_image.hpp"
#include "planner/map/global/global_map.hpp"
#include "planner/map/voxel_box.hpp"
#include "server/files/input_error.hpp"

namespace gpa::server {

// Reads a single-channel 16-bit PNG in millimetres into metres. expected_width/height > 0 are
// checked ("... is 320 x 240, the camera is 640 x 480").
geometry::DepthImage readDepthPng(const std::string& path, int expected_width = 0,
                                  int expected_height = 0);
// Writes metres as a 16-bit PNG in millimetres (rounded; beyond 65.535 m and invalid -> 0).
void writeDepthPng(const std::string& path, const geometry::DepthImage& depth);

// A local grid's known voxels, stored compactly: the box around them and one state per voxel
// (0 unknown, 1 free, 2 occupied), x fastest (VoxelBox::linear). In a gzip file (zlib) a
// replan snapshot's grid takes about 10 kB where index lists took about 1 MB.
struct VoxelStates {
  map::VoxelBox box;
  std::vector<std::uint8_t> states;
};
// The smallest box holding every listed voxel (global indices), with their states.
VoxelStates voxelStates(const std::vector<Eigen::Vector3i>& free,
                        const std::vector<Eigen::Vector3i>& occupied, double resolution);
// The listed voxels back, free then occupied (global indices).
void voxelLists(const VoxelStates& v, std::vector<Eigen::Vector3i>& free,
                std::vector<Eigen::Vector3i>& occupied);
void writeVoxelStates(const std::string& path, const VoxelStates& v);
// Reads the states of `box` (its size from the document that names the file): the file must hold
// exactly box.count() of them, each 0, 1 or 2.
VoxelStates readVoxelStates(const std::string& path, const map::VoxelBox& box);

// Points of a PCD file (any PCL point type with x, y, z; non-finite points dropped).
std::vector<Eigen::Vector3f> readPointCloudPcd(const std::string& path);
void writePointCloudPcd(const std::string& path, const std::vector<Eigen::Vector3f>& points);

map::GlobalMap readOctreeBt(const std::string& path);
void writeOctreeBt(const std::string& path, const map::GlobalMap& map);

}  // namespace gpa::server
