// The global map as glue around two libraries: OctoMap's OcTree holds the map (its sensor model,
// raycasting insertion, occupancy queries, leaf iterators and .bt format), and PCL's VoxelGrid
// downsamples each scan before insertion. Nothing here is hand-written mapping beyond that glue,
// with one exception: readBinary checks a .bt stream's header and node structure before handing
// it to OcTree::readBinary, because OctoMap's reader has no depth limit and reads past the end of a
// truncated stream (undefined values, unbounded recursion) instead of reporting an error.
#include "planner/map/global/global_map.hpp"

#include <octomap/OcTree.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <array>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace gpa::map {

namespace {

constexpr unsigned kTreeDepth = 16;  // OctoMap's fixed tree depth (16-bit keys)

void checkConfig(const GlobalMapConfig& c) {
  const auto probability = [](double p) { return std::isfinite(p) && p > 0.0 && p < 1.0; };
  if (!(std::isfinite(c.resolution) && c.resolution > 0.0))
    throw std::invalid_argument("GlobalMapConfig.resolution: must be positive");
  if (!std::isfinite(c.downsample_leaf))
    throw std::invalid_argument("GlobalMapConfig.downsample_leaf: must be finite");
  if (!std::isfinite(c.max_range))
    throw std::invalid_argument("GlobalMapConfig.max_range: must be finite");
  if (!probability(c.prob_hit) || !probability(c.prob_miss) || !probability(c.clamp_min) ||
      !probability(c.clamp_max) || !probability(c.occupancy_threshold))
    throw std::invalid_argument("GlobalMapConfig: probabilities must lie in (0, 1)");
  if (!(c.clamp_min < c.clamp_max))
    throw std::invalid_argument("GlobalMapConfig: clamp_min must be below clamp_max");
}

// A .bt stream after checking: the header values, and where in `text` the node data (exactly
// `size` nodes) lies.
struct CheckedBinaryTree {
  std::string text;
  std::string id;
  unsigned size = 0;
  double resolution = 0.0;
  std::size_t data_begin = 0, data_end = 0;
};

// Walks the node encoding of OccupancyOcTreeBase::writeBinaryNode (two bytes per inner node, two
// bits per child: 01 occupied leaf, 10 free leaf, 11 inner node, 00 absent), in its order, without
// building anything; returns the number of bytes the tree takes and counts its nodes.
std::size_t checkNodes(const std::string& data, std::size_t pos, unsigned depth,
                       std::size_t& nodes) {
  if (pos + 2 > data.size())
    throw std::runtime_error("not a valid OctoMap binary tree: the node data is truncated");
  const std::array<unsigned char, 2> bytes{static_cast<unsigned char>(data[pos]),
                                           static_cast<unsigned char>(data[pos + 1])};
  pos += 2;
  std::array<bool, 8> inner{};
  bool any_child = false;
  for (unsigned i = 0; i < 8; ++i) {
    const unsigned byte = bytes[i / 4];
    const unsigned bit = 2 * (i % 4);
    const bool b0 = ((byte >> bit) & 1u) != 0;
    const bool b1 = ((byte >> (bit + 1)) & 1u) != 0;
    if (b0 || b1) {
      ++nodes;
      any_child = true;
    }
    inner[i] = b0 && b1;
  }
  if (!any_child && depth > 0)
    throw std::runtime_error("not a valid OctoMap binary tree: an inner node has no children");
  for (unsigned i = 0; i < 8; ++i) {
    if (!inner[i]) continue;
    if (depth + 1 >= kTreeDepth)
      throw std::runtime_error("not a valid OctoMap binary tree: nodes below the tree depth of 16");
    pos = checkNodes(data, pos, depth + 1, nodes);
  }
  return pos;
}

// The header as AbstractOcTree::readHeader reads it (first line, then `id`, `size`, `res`,
// comment lines and `data`), and the node data after it.
CheckedBinaryTree checkBinaryTree(std::istream& in) {
  CheckedBinaryTree tree;
  tree.text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  const std::string& text = tree.text;
  if (text.empty()) throw std::runtime_error("not an OctoMap binary tree: the stream is empty");
  static const std::string kFirstLine = "# Octomap OcTree binary file";
  if (text.compare(0, kFirstLine.size(), kFirstLine) != 0)
    throw std::runtime_error("not an OctoMap binary tree: the first line is not '" + kFirstLine +
                             "'");
  constexpr std::size_t kMaxHeader = 1 << 16;  // OctoMap writes about 150 bytes
  std::istringstream header(text.substr(0, kMaxHeader));
  std::string line;
  std::getline(header, line);
  bool have_size = false;
  bool have_data = false;
  std::string token;
  while (header >> token) {
    if (token == "data") {
      have_data = true;
      header.ignore(std::numeric_limits<std::streamsize>::max(), '\n');  // the rest of the line
      break;
    }
    if (token == "id") {
      header >> tree.id;
    } else if (token == "res") {
      if (!(header >> tree.resolution))
        throw std::runtime_error("not a valid OctoMap binary tree: 'res' is not a number");
    } else if (token == "size") {
      long long size = -1;
      if (!(header >> size) || size < 0 || size > std::numeric_limits<unsigned>::max())
        throw std::runtime_error("not a valid OctoMap binary tree: 'size' is not a node count");
      tree.size = static_cast<unsigned>(size);
      have_size = true;
    } else {  // a comment, or a keyword OctoMap skips too
      header.ignore(std::numeric_limits<std::streamsize>::max(), '\n');
    }
  }
  if (!have_data)
    throw std::runtime_error(
        "not a valid OctoMap binary tree: no 'data' line ends the header (in its first 64 KiB)");
  if (tree.id.empty())
    throw std::runtime_error("not a valid OctoMap binary tree: the header has no 'id'");
  if (!have_size)
    throw std::runtime_error("not a valid OctoMap binary tree: the header has no 'size'");
  if (!(std::isfinite(tree.resolution) && tree.resolution > 0.0))
    throw std::runtime_error(
        "not a valid OctoMap binary tree: 'res' must be a positive resolution");
  if (header.good())
    tree.data_begin = static_cast<std::size_t>(header.tellg());
  else if (text.size() <= kMaxHeader)
    tree.data_begin = text.size();  // the stream ends with the 'data' line
  else
    throw std::runtime_error(
        "not a valid OctoMap binary tree: no 'data' line ends the header (in its first 64 KiB)");
  tree.data_end = tree.data_begin;
  if (tree.size > 0) {
    std::size_t nodes = 1;  // the root
    tree.data_end = checkNodes(text, tree.data_begin, 0, nodes);
    if (nodes != tree.size)
      throw std::runtime_error("not a valid OctoMap binary tree: the header says " +
                               std::to_string(tree.size) + " nodes, the data holds " +
                               std::to_string(nodes));
  }
  return tree;
}

octomap::point3d toOcto(const Eigen::Vector3d& p) {
  return {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
}

}  // namespace

struct GlobalMap::Impl {
  GlobalMapConfig config;
  octomap::OcTree tree;
  double bound;  // |coordinate| below this has an OcTree key (keys are 16 bit around 0)

  explicit Impl(const GlobalMapConfig& c) : config(c), tree((checkConfig(c), c.resolution)) {
    tree.setProbHit(c.prob_hit);
    tree.setProbMiss(c.prob_miss);
    tree.setClampingThresMin(c.clamp_min);
    tree.setClampingThresMax(c.clamp_max);
    tree.setOccupancyThres(c.occupancy_threshold);
    bound = 0.999 * c.resolution * 32768.0;
  }

  bool inBounds(const Eigen::Vector3f& p) const {
    return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()) &&
           std::abs(p.x()) < bound && std::abs(p.y()) < bound && std::abs(p.z()) < bound;
  }

  // Calls f(node iterator) for every occupied leaf (pruned leaves included, at their own size).
  template <typename F>
  void forOccupiedLeaves(F&& f) const {
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
      if (tree.isNodeOccupied(*it)) f(it);
  }
};

GlobalMap::GlobalMap(const GlobalMapConfig& config) : impl_(std::make_unique<Impl>(config)) {}
GlobalMap::~GlobalMap() = default;
GlobalMap::GlobalMap(GlobalMap&&) noexcept = default;
GlobalMap& GlobalMap::operator=(GlobalMap&&) noexcept = default;

GlobalMap::InsertStats GlobalMap::insertScan(const std::vector<Eigen::Vector3f>& points_world,
                                             const Eigen::Vector3d& origin) {
  InsertStats stats;
  stats.input_points = points_world.size();
  if (!impl_->inBounds(origin.cast<float>()))
    throw std::invalid_argument("GlobalMap::insertScan: origin outside the map");

  auto cloud = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  cloud->reserve(points_world.size());
  for (const Eigen::Vector3f& p : points_world)
    if (impl_->inBounds(p)) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (cloud->empty()) return stats;

  pcl::PointCloud<pcl::PointXYZ> filtered;
  const double leaf = impl_->config.downsample_leaf;
  if (leaf > 0.0) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(cloud);
    grid.setLeafSize(static_cast<float>(leaf), static_cast<float>(leaf), static_cast<float>(leaf));
    grid.filter(filtered);
  } else {
    filtered = *cloud;
  }
  stats.inserted_points = filtered.size();

  octomap::Pointcloud scan;
  scan.reserve(filtered.size());
  for (const pcl::PointXYZ& p : filtered.points) scan.push_back(p.x, p.y, p.z);
  const double max_range = impl_->config.max_range > 0.0 ? impl_->config.max_range : -1.0;
  // Rays are cast per scan with duplicate cells merged (OctoMap's computeUpdate). lazy_eval =
  // false: inner nodes are updated and pruned on the way, so queries and iterators stay exact and
  // free space stays compact; lazy_eval + updateInnerOccupancy() walks the whole tree per scan and
  // never prunes (measured over 120 scans: 4.5x the nodes, the last scan 5x slower). discretize =
  // false: with downsample_leaf >= resolution the voxel grid leaves about one end point per leaf
  // already.
  impl_->tree.insertPointCloud(scan, toOcto(origin), max_range, /*lazy_eval=*/false,
                               /*discretize=*/false);
  return stats;
}

void GlobalMap::insertOccupied(const std::vector<Eigen::Vector3f>& points_world) {
  bool any = false;
  for (const Eigen::Vector3f& p : points_world) {
    if (!impl_->inBounds(p)) continue;
    impl_->tree.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true, /*lazy_eval=*/true);
    any = true;
  }
  if (any) impl_->tree.updateInnerOccupancy();
}

void GlobalMap::writeBinary(std::ostream& out) const {
  // The const variant: the maximum-likelihood tree as it is (writeBinary would first prune and
  // threshold the map itself).
  if (!impl_->tree.writeBinaryConst(out))
    throw std::runtime_error("cannot write the OctoMap binary tree");
}

GlobalMap GlobalMap::readBinary(std::istream& in) {
  CheckedBinaryTree checked = checkBinaryTree(in);
  GlobalMapConfig config;
  config.resolution = checked.resolution;
  GlobalMap map(config);
  // Hand OctoMap a canonical header (resolution at full precision) followed by the checked data.
  std::ostringstream header;
  header << "# Octomap OcTree binary file\nid " << checked.id << "\nsize " << checked.size
         << "\nres " << std::setprecision(17) << checked.resolution << "\ndata\n";
  std::string canonical = header.str();
  canonical.append(checked.text, checked.data_begin, checked.data_end - checked.data_begin);
  checked.text = std::string();
  std::istringstream stream(std::move(canonical));
  if (!map.impl_->tree.readBinary(stream) || map.impl_->tree.size() != checked.size)
    throw std::runtime_error("not a valid OctoMap binary tree: OctoMap could not read it");
  map.impl_->config.resolution = map.impl_->tree.getResolution();
  map.impl_->bound = 0.999 * map.impl_->config.resolution * 32768.0;
  return map;
}

std::size_t GlobalMap::occupiedCount() const {
  std::size_t count = 0;
  impl_->forOccupiedLeaves(
      [&](const auto& it) { count += std::size_t{1} << (3 * (kTreeDepth - it.getDepth())); });
  return count;
}

double GlobalMap::resolution() const { return impl_->tree.getResolution(); }

bool GlobalMap::isOccupied(const Eigen::Vector3d& p) const {
  if (!impl_->inBounds(p.cast<float>())) return false;
  const octomap::OcTreeNode* node = impl_->tree.search(p.x(), p.y(), p.z());
  return node != nullptr && impl_->tree.isNodeOccupied(node);
}

std::vector<Eigen::Vector3f> GlobalMap::occupiedVoxelCenters() const {
  std::vector<Eigen::Vector3f> centers;
  centers.reserve(occupiedCount());
  const double res = impl_->tree.getResolution();
  impl_->forOccupiedLeaves([&](const auto& it) {
    const unsigned depth = it.getDepth();
    if (depth == kTreeDepth) {
      const octomap::point3d c = it.getCoordinate();
      centers.emplace_back(c.x(), c.y(), c.z());
      return;
    }
    // A pruned leaf stands for n^3 leaves of the full resolution.
    const int n = 1 << (kTreeDepth - depth);
    const octomap::point3d c = it.getCoordinate();
    const double corner = -0.5 * it.getSize() + 0.5 * res;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          centers.emplace_back(static_cast<float>(c.x() + corner + i * res),
                               static_cast<float>(c.y() + corner + j * res),
                               static_cast<float>(c.z() + corner + k * res));
  });
  return centers;
}

std::vector<DisplayVoxel> GlobalMap::occupiedForDisplay(std::size_t max_voxels) const {
  const octomap::OcTree& tree = impl_->tree;
  std::vector<DisplayVoxel> voxels;
  if (tree.getRoot() == nullptr || max_voxels == 0) return voxels;
  // One pass over the tree: count[d] = occupied voxels when the tree is cut at depth d, i.e. the
  // occupied nodes at depth d plus the occupied leaves above it (inner nodes hold the maximum of
  // their children, so an inner node is occupied when any child is).
  std::array<std::size_t, kTreeDepth + 1> leaf_from{};  // occupied leaves at depth d
  std::array<std::size_t, kTreeDepth + 1> inner_at{};   // occupied inner nodes at depth d
  for (auto it = tree.begin_tree(), end = tree.end_tree(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    if (it.isLeaf())
      ++leaf_from[it.getDepth()];
    else
      ++inner_at[it.getDepth()];
  }
  unsigned depth = kTreeDepth + 1;  // none fits yet
  std::size_t leaves_above = 0;
  for (unsigned d = 0; d <= kTreeDepth; ++d) {
    leaves_above += leaf_from[d];
    if (leaves_above + inner_at[d] <= max_voxels) depth = d;
  }
  if (depth > kTreeDepth) return voxels;
  if (depth == 0) {  // begin_leafs(0) means the full depth; the root alone
    if (tree.isNodeOccupied(tree.getRoot()))
      voxels.push_back({Eigen::Vector3f::Zero(), static_cast<float>(tree.getNodeSize(0))});
    return voxels;
  }
  voxels.reserve(leaves_above + inner_at[depth]);
  for (auto it = tree.begin_leafs(static_cast<unsigned char>(depth)), end = tree.end_leafs();
       it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    voxels.push_back({Eigen::Vector3f(c.x(), c.y(), c.z()), static_cast<float>(it.getSize())});
  }
  return voxels;
}

}  // namespace gpa::map
