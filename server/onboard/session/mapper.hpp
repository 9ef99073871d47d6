// The mapper thread: the global map (OctoMap, planner/map/global) of the scene's voxels, fed
// with the depth frames the control thread hands it (a newest-wins JobWorker: a frame not yet begun
// is replaced by a newer one; an exception while inserting one ends the process, as one
// escaping any thread does). A frame of another flight than the map's starts a new map. What it
// shows (the occupied voxels, nearest first, at most max_voxels) is read from any thread.
#pragma once

#include <cstddef>
#include <mutex>
#include <optional>
#include <vector>

#include "hardware/link/sensors.hpp"
#include "planner/geometry/camera.hpp"
#include "planner/map/global/global_map.hpp"
#include "server/onboard/session/job_worker.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::session {

class Mapper {
 public:
  Mapper(const geometry::CameraModel& depth_camera, std::size_t max_voxels);
  ~Mapper() = default;  // a frame not yet begun is dropped, the one being inserted finished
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
  void insert(Request& request);  // on the worker's thread

  const geometry::CameraModel camera_;
  const std::size_t max_voxels_;
  std::optional<map::GlobalMap> global_;  // (the worker's)
  int flight_of_map_ = -1;                // (the worker's)
  mutable std::mutex mutex_;              // guards the two below
  int map_flight_ = -1;                   // the flight the display voxels belong to
  std::vector<SceneVoxel> display_;
  JobWorker<Request> worker_;  // last: it runs insert() once everything above is made
};

}  // namespace gpa::session
