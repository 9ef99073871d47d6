// The error every reader of user input throws: its message names the offending field or file,
// e.g. "waypoints[2][1]: expected a number" or "map.depth_frames[0].image: cannot open 'a.png'".
#pragma once

#include <stdexcept>

namespace gpa::server {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gpa::server
