#include "hardware/pupil/pupil_messages.hpp"

#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"

namespace gpa::pupil {
namespace {

using nlohmann::json;

constexpr std::size_t kMaxPayloadBytes = 1 << 20;
constexpr std::size_t kMaxGazePerMessage = 1000;  // a surface event batches one world frame's gaze

PupilGaze readDatum(const fields::Field& d, bool surface) {
  d.object();
  PupilGaze g;
  const Eigen::Vector2d p = d["norm_pos"].vec<2>();
  g.x = p.x();
  g.y = p.y();
  g.confidence = d["confidence"].number(0.0, 1.0);
  g.timestamp = d["timestamp"].number();
  g.on_surface = surface ? d["on_surf"].boolean() : true;
  return g;
}

}  // namespace

std::vector<PupilGaze> decodeGaze(std::string_view topic, std::span<const std::uint8_t> payload,
                                  std::string_view subscription) {
  const std::string where(topic);
  const bool surface = subscription.starts_with("surfaces.");
  const bool topic_ok = surface ? topic == subscription : topic.starts_with("gaze.");
  if (!topic_ok)
    throw MessageError(where + ": not the subscribed topic (" + std::string(subscription) + ")");
  if (payload.size() > kMaxPayloadBytes)
    throw MessageError(where + ": " + std::to_string(payload.size()) +
                       " bytes, over the limit of " + std::to_string(kMaxPayloadBytes));
  json doc;
  try {
    doc = json::from_msgpack(payload.begin(), payload.end());
  } catch (const json::exception& e) {
    throw MessageError(where + ": not MessagePack: " + e.what());
  }
  try {
    const fields::Field root(doc);
    root.object();
    std::vector<PupilGaze> out;
    if (surface) {
      const std::string name(subscription.substr(std::string_view("surfaces.").size()));
      if (root["name"].string(256) != name)
        root["name"].fail("expected the surface \"" + name + "\", got " + root["name"].shown());
      root["gaze_on_surfaces"].each(
          [&](const fields::Field& d) { out.push_back(readDatum(d, true)); }, 0,
          kMaxGazePerMessage);
    } else {
      out.push_back(readDatum(root, false));
    }
    return out;
  } catch (const fields::FieldError& e) {
    throw MessageError(where + ": " + e.what());
  }
}

}  // namespace gpa::pupil
