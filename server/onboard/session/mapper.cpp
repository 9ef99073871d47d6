#include "server/onboard/session/mapper.hpp"

#include <utility>

#include "planner/map/depth_points.hpp"
#include "planner/map/global/global_map.hpp"

namespace gpa::session {

Mapper::Mapper(const geometry::CameraModel& depth_camera, std::size_t max_voxels)
    : camera_(depth_camera),
      max_voxels_(max_voxels),
      worker_(Backlog::kNewestWins, [this](Request& r) { insert(r); }) {}

void Mapper::submit(int flight, link::DepthFrame frame) {
  worker_.submit(Request{flight, std::move(frame)});
}

std::vector<SceneVoxel> Mapper::voxels(int flight) const {
  std::lock_guard lock(mutex_);
  return map_flight_ == flight ? display_ : std::vector<SceneVoxel>{};
}

void Mapper::insert(Request& r) {
  if (r.flight != flight_of_map_ || !global_) {  // a new flight maps afresh
    global_.emplace();
    flight_of_map_ = r.flight;
  }
  const std::vector<Eigen::Vector3f> points =
      map::depthToWorldPoints(r.frame.image, camera_, r.frame.pose);
  const Eigen::Vector3d origin =
      (r.frame.pose.worldFromBody() * camera_.body_from_camera).translation();
  global_->insertScan(points, origin);
  std::vector<SceneVoxel> display;
  for (const map::DisplayVoxel& v : global_->occupiedForDisplay(max_voxels_))
    display.push_back({v.center, v.size});
  std::lock_guard lock(mutex_);
  map_flight_ = flight_of_map_;
  display_ = std::move(display);
}

}  // namespace gpa::session
