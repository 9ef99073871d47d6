// The mapper thread: the global map (OctoMap, planner/map/global) of the scene's voxels, fed
// with the depth frames the control thread hands it (newest wins: a frame not yet begun is
// replaced by a newer one). A frame of another flight than the map's starts a new map. What it
// shows (the occupied voxels, nearest first, at most max_voxels) is read from any thread.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "planner/geometry/camera.hpp"
#include "server/session/messages.hpp"

namespace gpa::session {

class Mapper {
 public:
  Mapper(const geometry::CameraModel& depth_camera, std::size_t max_voxels);
  ~Mapper();  // a frame not yet begun is dropped
  Mapper(const Mapper&) = delete;
  Mapper& operator=(const Mapper&) = delete;

  void submit(int flight, link::DepthFrame frame);  // any thread
  // The mapped voxels of `flight` (none while the map is another flight's).
  std::vector<SceneVoxel> voxels(int flight) const;

 private:
  struct Request {
    int flight = 0;
    link::DepthFrame frame;
  };
  void loop();

  const geometry::CameraModel camera_;
  const std::size_t max_voxels_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Request> request_;  // newest wins
  bool quit_ = false;
  int map_flight_ = -1;  // the flight the display voxels belong to
  std::vector<SceneVoxel> display_;
  std::thread thread_;
};

}  // namespace gpa::session
