#include "server/offline/plan/recorded_flight.hpp"

#include <cstring>
#include <nlohmann/json.hpp>

#include "server/files/mcap/mcap_reader.hpp"
#include "server/onboard/session/messages.hpp"

namespace gpa::server {
namespace {

using nlohmann::json;

Eigen::Vector3d vec3(const json& a) {
  return {a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>()};
}
Eigen::Vector3d xyz(const json& p) {
  return {p.at("x").get<double>(), p.at("y").get<double>(), p.at("z").get<double>()};
}

// A foxglove.RawImage of the depth camera: 16UC1 millimetres (as the taps and a D435 have them,
// read back as the simulated camera makes them) or 32FC1 metres.
geometry::DepthImage depthImage(const json& m) {
  const int width = m.at("width").get<int>(), height = m.at("height").get<int>();
  const std::string encoding = m.at("encoding").get<std::string>();
  const std::optional<std::string> bytes =
      session::base64Decode(m.at("data").get_ref<const std::string&>());
  if (!bytes) throw std::invalid_argument("data is not base64");
  const int size = encoding == "16UC1" ? 2 : encoding == "32FC1" ? 4 : 0;
  if (size == 0) throw std::invalid_argument("encoding " + encoding + " (16UC1 or 32FC1 only)");
  if (width <= 0 || height <= 0 ||
      bytes->size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * size)
    throw std::invalid_argument("data is not width x height pixels");
  geometry::DepthImage image(width, height);
  const auto* b = reinterpret_cast<const unsigned char*>(bytes->data());
  for (std::size_t i = 0; i < image.depth.size(); ++i) {
    if (size == 2) {
      const unsigned mm = b[2 * i] | (static_cast<unsigned>(b[2 * i + 1]) << 8);
      image.depth[i] = static_cast<float>(mm) * 0.001f;  // (session/millimetre_depth)
    } else {
      const std::uint32_t u = b[4 * i] | (static_cast<std::uint32_t>(b[4 * i + 1]) << 8) |
                              (static_cast<std::uint32_t>(b[4 * i + 2]) << 16) |
                              (static_cast<std::uint32_t>(b[4 * i + 3]) << 24);
      std::memcpy(&image.depth[i], &u, 4);
    }
  }
  return image;
}

struct Reading {
  RecordedFlight flight;
  RecordedTick tick;  // the one being gathered
  std::optional<link::VehicleState> vehicle;
  std::optional<std::pair<std::uint64_t, geometry::DepthImage>> depth_image;  // awaiting its pose
  std::optional<std::string> flight_config;
  bool gap = false;
  std::uint32_t next_depth_sequence = 0;

  // Inputs are whole up to tick t (the one before the gap).
  void note(const std::string& what, double t) {
    if (gap) return;
    gap = true;
    flight.note = what;
    flight.inputs_complete_until = t;
  }
  void polledAt(const json& m, const char* what) {
    // Each input carries the tick that took it: the file's order must agree.
    const double polled = m.at("polled_t").get<double>();
    if (!flight.ticks.empty() && polled <= flight.ticks.back().t)
      note(std::string("a ") + what + " taken at t = " + std::to_string(polled) +
               " s lies after that tick's setpoint",
           flight.ticks.back().t);
  }
  void message(const std::string& topic, const mcap::Message& msg) {
    if (topic == "/session/events") {
      const json m = json::parse(msg.data);
      if (m.value("kind", "") == "suspend") tick.suspend = m.value("message", "suspended");
      return;
    }
    if (topic == "/plan/stats") {
      flight.replans.push_back(msg.data);
      return;
    }
    if (topic.rfind("/input/", 0) != 0 && topic != "/output/setpoint") return;
    const json m = json::parse(msg.data);
    if (topic == "/input/vehicle") {
      link::VehicleState s;
      s.t = m.at("t").get<double>();
      s.position = vec3(m.at("p"));
      s.velocity = vec3(m.at("v"));
      s.acceleration = vec3(m.at("a"));
      const json& q = m.at("q");
      s.attitude = Eigen::Quaterniond(q.at(3).get<double>(), q.at(0).get<double>(),
                                      q.at(1).get<double>(), q.at(2).get<double>());
      s.angular_velocity = vec3(m.at("w"));
      s.armed = m.at("armed").get<bool>();
      vehicle = s;
    } else if (topic == "/input/depth") {
      if (msg.sequence != next_depth_sequence)
        note("the recording dropped depth frames before t = " +
                 std::to_string(flight.ticks.empty() ? 0.0 : flight.ticks.back().t) + " s",
             flight.ticks.empty() ? 0.0 : flight.ticks.back().t);
      next_depth_sequence = msg.sequence + 1;
      depth_image.emplace(msg.log_time, depthImage(m));
    } else if (topic == "/input/depth_pose") {
      if (!depth_image || depth_image->first != msg.log_time) {
        note("the recording dropped the depth frame taken at t = " +
                 std::to_string(m.at("t").get<double>()) + " s",
             flight.ticks.empty() ? 0.0 : flight.ticks.back().t);
        depth_image.reset();
        return;
      }
      polledAt(m, "depth frame");
      link::DepthFrame f;
      f.t = m.at("t").get<double>();
      f.image = std::move(depth_image->second);
      depth_image.reset();
      const json& pose = m.at("pose");
      f.pose.position = xyz(pose.at("position"));
      const json& q = pose.at("orientation");
      f.pose.orientation = Eigen::Quaterniond(q.at("w").get<double>(), q.at("x").get<double>(),
                                              q.at("y").get<double>(), q.at("z").get<double>());
      tick.depth = std::move(f);
    } else if (topic == "/input/gaze") {
      polledAt(m, "gaze sample");
      intent::GazeSample g;
      g.t = m.at("t").get<double>();
      g.pixel = {m.at("u").get<double>(), m.at("v").get<double>()};
      g.confidence = m.at("confidence").get<double>();
      tick.gaze.push_back(g);
    } else if (topic == "/input/throttle") {
      polledAt(m, "throttle sample");
      tick.throttle = link::ThrottleSample{m.at("t").get<double>(), m.at("value").get<double>()};
    } else if (topic == "/input/sticks") {
      tick.sticks = intent::RcSticks{m.at("roll").get<double>(), m.at("pitch").get<double>(),
                                     m.at("climb").get<double>()};
    } else if (topic == "/output/setpoint") {
      link::TrajectorySetpoint& s = tick.setpoint;
      s.t = m.at("t").get<double>();
      s.position = vec3(m.at("p"));
      s.velocity = vec3(m.at("v"));
      s.acceleration = vec3(m.at("a"));
      s.jerk = vec3(m.at("j"));
      s.yaw = m.at("yaw").get<double>();
      s.yaw_rate = m.at("yaw_rate").get<double>();
      tick.t = s.t;
      tick.vehicle = vehicle;
      flight.ticks.push_back(std::move(tick));
      tick = {};
    }
  }
};

}  // namespace

RecordedFlight readRecordedFlight(const std::filesystem::path& file) {
  const std::string name = file.string();
  Reading r;
  r.flight.file = file;
  std::map<std::uint16_t, std::string> topics;
  mcap::ScanResult scan;
  try {
    mcap::McapReader reader(file);
    mcap::ScanVisitor v;
    v.channel = [&](const mcap::Channel& c) { topics[c.id] = c.topic; };
    v.attachment = [&](const mcap::Attachment& a) {
      if (a.name == "config/flight.json") r.flight_config = a.data;
    };
    v.metadata = [&](const mcap::Metadata& m) {
      r.flight.metadata[m.name] = {m.metadata.begin(), m.metadata.end()};
    };
    v.message = [&](const mcap::Message& m) {
      const auto topic = topics.find(m.channel_id);
      if (topic == topics.end()) return;
      try {
        r.message(topic->second, m);
      } catch (const std::exception& e) {  // json's and depthImage's
        throw InputError(name + ": " + topic->second + " message " + std::to_string(m.sequence) +
                         ": " + e.what());
      }
    };
    scan = reader.scan(v);
  } catch (const mcap::McapError& e) {
    throw InputError(e.what());
  }
  if (!r.flight_config)
    throw InputError(name +
                     ": no config/flight.json attachment (not a flight recording, or one "
                     "written before recordings held their flight config)");
  try {
    r.flight.config = runtime::parseFlightConfig(*r.flight_config);
  } catch (const InputError& e) {
    throw InputError(name + ": config/flight.json: " + e.what());
  }
  if (r.flight.ticks.empty())
    throw InputError(name + ": no /output/setpoint messages: the runtime never ticked");
  r.flight.file_complete = scan.complete;
  if (scan.fault) {
    const std::string fault = "the file ends early: " + mcap::describe(*scan.fault);
    r.flight.note = r.flight.note.empty() ? fault : r.flight.note + "; " + fault;
  }
  if (!r.gap) r.flight.inputs_complete_until = r.flight.ticks.back().t;
  return std::move(r.flight);
}

}  // namespace gpa::server
