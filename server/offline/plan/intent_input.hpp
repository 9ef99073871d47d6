// The input of gpa-plan's intent and replan modes (private to server/offline/plan): the depth
// frame, the cameras, the gaze samples, the filtered gaze or the sticks, the intent tunables; and
// the intent report both modes write.
#pragma once

#include <cstddef>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "planner/intent/intent.hpp"
#include "server/files/problem_io.hpp"

namespace gpa::fields {
class Field;
}

namespace gpa::server::problem {

// "intent": the intent tunables, every key optional (defaults: planner/intent/*.hpp).
intent::IntentConfig intentConfigFromJson(const fields::Field& j, intent::IntentConfig c);

struct IntentInput {
  DepthFrame frame;           // the depth image, its camera and the body pose
  geometry::CameraModel fpv;  // the camera the operator looks at
  std::vector<intent::GazeSample> gaze;
  std::optional<intent::RcSticks> rc;  // the RC-only baseline instead of gaze,
  std::optional<double> rc_heading;    // ... read about this heading (rad), else the pose's
  std::optional<intent::FilteredGaze> fixation;  // or the filter's output itself (a snapshot)
  double time = 0.0;                             // when the intent is taken
  intent::IntentConfig config;
};

// depth, pose, fpv?, one of gaze / fixation / rc, time?, intent?; the depth image is read last.
IntentInput parseIntentInput(const fields::Field& in, const std::string& base_dir);

// The gaze filter over the input's samples, at the input's time.
struct FilterRun {
  intent::FilteredGaze gaze;
  std::size_t accepted = 0, blinks = 0;
};
FilterRun filterGaze(const IntentInput& in);

// The intent-mode report of an intent.
nlohmann::json intentReport(const IntentInput& in, const std::optional<FilterRun>& filtered,
                            const intent::Intent& i, double ms);

}  // namespace gpa::server::problem
