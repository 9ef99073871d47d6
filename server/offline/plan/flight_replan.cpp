#include "server/offline/plan/flight_replan.hpp"

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "server/onboard/session/publishers.hpp"

namespace gpa::server {
namespace {

using nlohmann::json;

// The recorded tick the runtime is in; each source hands over that tick's inputs, once.
struct Cursor {
  const RecordedTick* tick = nullptr;
};

class ReplayVehicle final : public link::Vehicle {
 public:
  explicit ReplayVehicle(const Cursor& c) : c_(c) {}
  link::VehicleState state() const override {
    if (!c_.tick->vehicle)
      throw std::runtime_error(
          "the recording holds no vehicle state before t = " + std::to_string(c_.tick->t) + " s");
    return *c_.tick->vehicle;
  }
  void command(const link::TrajectorySetpoint& s) override { commanded = s; }
  link::TrajectorySetpoint commanded;

 private:
  const Cursor& c_;
};

class ReplayDepthCamera final : public link::DepthCamera {
 public:
  ReplayDepthCamera(const Cursor& c, const geometry::CameraModel& model) : c_(c), model_(model) {}
  const geometry::CameraModel& model() const override { return model_; }
  std::optional<link::DepthFrame> poll(double) override { return c_.tick->depth; }

 private:
  const Cursor& c_;
  geometry::CameraModel model_;
};

class ReplayGaze final : public link::GazeSource {
 public:
  explicit ReplayGaze(const Cursor& c) : c_(c) {}
  std::vector<intent::GazeSample> poll(double) override { return c_.tick->gaze; }

 private:
  const Cursor& c_;
};

class ReplayThrottle final : public link::ThrottleSource {
 public:
  explicit ReplayThrottle(const Cursor& c) : c_(c) {}
  std::optional<link::ThrottleSample> poll(double) override { return c_.tick->throttle; }

 private:
  const Cursor& c_;
};

class ReplaySticks final : public link::SticksSource {
 public:
  explicit ReplaySticks(const Cursor& c) : c_(c) {}
  std::optional<intent::RcSticks> poll(double) override { return c_.tick->sticks; }

 private:
  const Cursor& c_;
};

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool sameBits(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return sameBits(a.x(), b.x()) && sameBits(a.y(), b.y()) && sameBits(a.z(), b.z());
}
bool sameBits(const link::TrajectorySetpoint& a, const link::TrajectorySetpoint& b) {
  return sameBits(a.t, b.t) && sameBits(a.position, b.position) &&
         sameBits(a.velocity, b.velocity) && sameBits(a.acceleration, b.acceleration) &&
         sameBits(a.jerk, b.jerk) && sameBits(a.yaw, b.yaw) && sameBits(a.yaw_rate, b.yaw_rate);
}

// The keys of two /plan/stats messages that differ, stage times aside (they are the machine's).
// Numbers are JSON's shortest round trip on both sides, so equal text is equal bits.
std::vector<std::string> differingKeys(const std::string& recorded, const std::string& rerun) {
  const json a = json::parse(recorded), b = json::parse(rerun);
  static const char* const kTimes[] = {"solve_ms",      "esdf_ms",        "intent_ms",
                                       "optimize_ms",   "cpu_ms",         "esdf_cpu_ms",
                                       "intent_cpu_ms", "optimize_cpu_ms"};
  std::vector<std::string> out;
  for (const auto& [key, value] : a.items()) {
    if (std::find(std::begin(kTimes), std::end(kTimes), key) != std::end(kTimes)) continue;
    const json other = b.contains(key) ? b.at(key) : json();
    if (key == "cost" && value.is_object() && other.is_object()) {
      for (const auto& [term, v] : value.items())
        if (!other.contains(term) || other.at(term).dump() != v.dump())
          out.push_back("cost." + term);
    } else if (key == "cost" && value.is_null()) {
      continue;  // recorded without its cost terms (not the newest when published)
    } else if (other.dump() != value.dump()) {
      out.push_back(key);
    }
  }
  return out;
}

// "a.b.c: x -> y" for each leaf that differs.
void configChanges(const json& a, const json& b, const std::string& path,
                   std::vector<std::string>& out) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items())
      configChanges(value, b.contains(key) ? b.at(key) : json(), path + "." + key, out);
    return;
  }
  if (a.dump() != b.dump()) out.push_back(path.substr(1) + ": " + a.dump() + " -> " + b.dump());
}

}  // namespace

FlightReplan replanFlight(const RecordedFlight& flight, const runtime::RuntimeConfig& config) {
  FlightReplan out;
  runtime::FlightConfig changed = flight.config;
  changed.runtime = config;
  configChanges(json::parse(runtime::flightConfigJson(flight.config)),
                json::parse(runtime::flightConfigJson(changed)), "", out.config_changes);

  Cursor cursor;
  ReplayVehicle vehicle(cursor);
  ReplayDepthCamera depth(cursor, flight.config.depth_camera);
  ReplayGaze gaze(cursor);
  ReplayThrottle throttle(cursor);
  ReplaySticks sticks(cursor);
  const bool rc = flight.config.rc;
  runtime::Runtime runtime(config, vehicle, depth, flight.config.fpv_camera, throttle,
                           rc ? nullptr : &gaze, rc ? &sticks : nullptr);
  std::vector<std::string> rerun_stats;
  bool setpoints_agree = true;
  for (const RecordedTick& tick : flight.ticks) {
    cursor.tick = &tick;
    if (tick.suspend) runtime.suspend(*tick.suspend);
    const std::size_t before = runtime.stats().history.size();
    runtime.tick(tick.t);
    for (std::size_t k = before; k < runtime.stats().history.size(); ++k)
      rerun_stats.push_back(session::planStatsJson(session::planStatsOf(
          runtime.stats().history[k], runtime, k + 1 == runtime.stats().history.size())));
    ++out.ticks;
    const link::TrajectorySetpoint& s = vehicle.commanded;
    out.max_setpoint_distance =
        std::max(out.max_setpoint_distance, (s.position - tick.setpoint.position).norm());
    if (sameBits(s, tick.setpoint)) {
      ++out.setpoints_identical;
    } else {
      if (!out.first_setpoint_difference_t) out.first_setpoint_difference_t = tick.t;
      if (tick.t <= flight.inputs_complete_until) setpoints_agree = false;
    }
  }
  out.rerun_stats = runtime.stats();
  out.recorded_replans = static_cast<int>(flight.replans.size());
  out.rerun_replans = static_cast<int>(rerun_stats.size());
  bool replans_agree = true;
  // Paired by their tick (a replan's tick is the inputs', whatever the config): one side alone
  // is a replan the other did not make.
  auto timeOf = [](const std::string& stats) { return json::parse(stats).at("t").get<double>(); };
  std::size_t i = 0, k = 0;
  while (i < flight.replans.size() || k < rerun_stats.size()) {
    const double a = i < flight.replans.size() ? timeOf(flight.replans[i]) : 1e300;
    const double b = k < rerun_stats.size() ? timeOf(rerun_stats[k]) : 1e300;
    ReplanComparison c;
    c.t = std::min(a, b);
    if (a <= b) c.recorded = flight.replans[i++];
    if (b <= a) c.rerun = rerun_stats[k++];
    if (c.recorded.empty() || c.rerun.empty()) {
      c.differing.push_back(c.recorded.empty() ? "recorded" : "rerun");
    } else {
      c.differing = differingKeys(c.recorded, c.rerun);
    }
    // (A file cut short may end between a replan's setpoint and its statistics.)
    const bool last = i == flight.replans.size() && k == rerun_stats.size();
    const bool cut_off = !flight.file_complete && c.recorded.empty() && last;
    if (c.differing.empty()) {
      ++out.replans_identical;
    } else if (c.t <= flight.inputs_complete_until && !cut_off) {
      replans_agree = false;
    }
    out.replans.push_back(std::move(c));
  }
  out.reproduced = setpoints_agree && replans_agree;
  return out;
}

std::string flightReplanJson(const RecordedFlight& flight, const FlightReplan& r) {
  auto brief = [](const std::string& stats) -> json {
    if (stats.empty()) return nullptr;
    const json m = json::parse(stats);
    return {{"status", m.at("status")},         {"reason", m.at("reason")},
            {"iterations", m.at("iterations")}, {"restarts", m.at("restarts")},
            {"duration", m.at("duration")},     {"cost", m.at("cost")},
            {"solve_ms", m.at("solve_ms")}};
  };
  auto counts = [&](bool recorded_side) {
    json c = {{"planned", 0}, {"failed", 0}, {"hover", 0}};
    for (const ReplanComparison& p : r.replans) {
      const std::string& s = recorded_side ? p.recorded : p.rerun;
      if (s.empty()) continue;
      const std::string status = json::parse(s).at("status").get<std::string>();
      c[status] = c.value(status, 0) + 1;
    }
    return c;
  };
  // Stage times: the recorded machine's and this one's, p50 and p99 (ms, all stages).
  auto percentiles = [](std::vector<double> v) -> json {
    if (v.empty()) return nullptr;
    std::sort(v.begin(), v.end());
    auto at = [&](double q) {
      return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
    };
    return {{"p50", at(0.5)}, {"p99", at(0.99)}, {"max", v.back()}};
  };
  std::vector<double> recorded_ms, rerun_ms;
  json list = json::array();
  for (const ReplanComparison& p : r.replans) {
    if (!p.recorded.empty()) recorded_ms.push_back(json::parse(p.recorded).value("solve_ms", 0.0));
    if (!p.rerun.empty()) rerun_ms.push_back(json::parse(p.rerun).value("solve_ms", 0.0));
    list.push_back({{"t", p.t},
                    {"identical", p.differing.empty()},
                    {"differing", p.differing},
                    {"recorded", brief(p.recorded)},
                    {"rerun", brief(p.rerun)}});
  }
  json first = nullptr;
  for (const ReplanComparison& p : r.replans)
    if (!p.differing.empty()) {
      first = {{"t", p.t}, {"differing", p.differing}};
      break;
    }
  const json out = {
      {"mode", "replay"},
      {"file", flight.file.string()},
      {"metadata", flight.metadata},
      {"intent", flight.config.rc ? "rc" : "gaze"},
      {"config_changes", r.config_changes},
      {"note", flight.note},
      {"inputs_complete_until", flight.inputs_complete_until},
      {"ticks", r.ticks},
      {"duration_s", flight.ticks.back().t - flight.ticks.front().t},
      {"reproduced", r.reproduced},
      {"setpoints",
       {{"identical", r.setpoints_identical},
        {"different", r.ticks - r.setpoints_identical},
        {"max_distance_m", r.max_setpoint_distance},
        {"first_difference_t",
         r.first_setpoint_difference_t ? json(*r.first_setpoint_difference_t) : json(nullptr)}}},
      {"replans",
       {{"recorded", r.recorded_replans},
        {"rerun", r.rerun_replans},
        {"identical", r.replans_identical},
        {"first_difference", first},
        {"status", {{"recorded", counts(true)}, {"rerun", counts(false)}}},
        {"solve_ms", {{"recorded", percentiles(recorded_ms)}, {"rerun", percentiles(rerun_ms)}}},
        {"list", list}}}};
  return out.dump(1);
}

}  // namespace gpa::server
