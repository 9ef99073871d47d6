#include "server/session/mapper.hpp"

#include <utility>

#include "planner/map/depth_points.hpp"
#include "planner/map/global/global_map.hpp"

namespace gpa::session {

Mapper::Mapper(const geometry::CameraModel& depth_camera, std::size_t max_voxels)
    : camera_(depth_camera), max_voxels_(max_voxels), thread_([this] { loop(); }) {}

Mapper::~Mapper() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void Mapper::submit(int flight, link::DepthFrame frame) {
  {
    std::lock_guard lock(mutex_);
    request_ = Request{flight, std::move(frame)};
  }
  wake_.notify_one();
}

std::vector<SceneVoxel> Mapper::voxels(int flight) const {
  std::lock_guard lock(mutex_);
  return map_flight_ == flight ? display_ : std::vector<SceneVoxel>{};
}

void Mapper::loop() {
  std::optional<map::GlobalMap> global;
  int flight_of_map = -1;
  for (;;) {
    Request r;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return quit_ || request_.has_value(); });
      if (quit_) return;
      r = std::move(*request_);
      request_.reset();
    }
    if (r.flight != flight_of_map || !global) {  // a new flight maps afresh
      global.emplace();
      flight_of_map = r.flight;
    }
    const std::vector<Eigen::Vector3f> points =
        map::depthToWorldPoints(r.frame.image, camera_, r.frame.pose);
    const Eigen::Vector3d origin =
        (r.frame.pose.worldFromBody() * camera_.body_from_camera).translation();
    global->insertScan(points, origin);
    std::vector<SceneVoxel> display;
    for (const map::DisplayVoxel& v : global->occupiedForDisplay(max_voxels_))
      display.push_back({v.center, v.size});
    std::lock_guard lock(mutex_);
    map_flight_ = flight_of_map;
    display_ = std::move(display);
  }
}

}  // namespace gpa::session
