#include "server/api/foxglove_protocol.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

namespace gpa::api {
namespace {

using nlohmann::json;

// Client input may hold invalid UTF-8; what we echo of it must not make dump() throw.
std::string dumpJson(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

// A short, printable rendering of a JSON value for error messages.
std::string shown(const json& v) {
  std::string s = dumpJson(v);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

const char* typeName(const json& v) {
  switch (v.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    case json::value_t::string:
      return "a string";
    case json::value_t::boolean:
      return "a boolean";
    case json::value_t::number_integer:
    case json::value_t::number_unsigned:
    case json::value_t::number_float:
      return "a number";
    default:
      return "something else";
  }
}

// Thrown inside the parser only; parseTextFrame turns it into Parsed::error.
struct Bad {
  std::string message;
};

class Reader {
 public:
  Reader(std::string op, const ProtocolLimits& limits) : op_(std::move(op)), limits_(limits) {}

  [[noreturn]] void fail(const std::string& path, const std::string& what) const {
    throw Bad{op_ + ": " + path + ": " + what};
  }

  const json& field(const json& obj, const char* key, const std::string& path) const {
    const auto it = obj.find(key);
    if (it == obj.end()) fail(path.empty() ? key : path + "." + key, "missing");
    return *it;
  }
  static std::string at(const std::string& path, const char* key) {
    return path.empty() ? key : path + "." + key;
  }

  const json& array(const json& obj, const char* key, const std::string& path = {}) const {
    const json& v = field(obj, key, path);
    if (!v.is_array()) fail(at(path, key), std::string("must be an array, not ") + typeName(v));
    if (v.size() > limits_.max_items) {
      fail(at(path, key), std::to_string(v.size()) + " entries, over the limit of " +
                              std::to_string(limits_.max_items));
    }
    return v;
  }

  std::uint32_t uint32(const json& v, const std::string& path) const {
    if (v.is_number_unsigned()) {
      const auto u = v.get<std::uint64_t>();
      if (u > std::numeric_limits<std::uint32_t>::max())
        fail(path, "must fit in 32 bits, got " + shown(v));
      return static_cast<std::uint32_t>(u);
    }
    if (v.is_number_integer()) fail(path, "must not be negative, got " + shown(v));
    if (v.is_number_float()) fail(path, "must be an integer, got " + shown(v));
    fail(path, std::string("must be an unsigned integer, not ") + typeName(v));
  }

  std::string string(const json& v, const std::string& path, bool non_empty) const {
    if (!v.is_string()) fail(path, std::string("must be a string, not ") + typeName(v));
    const auto& s = v.get_ref<const std::string&>();
    if (non_empty && s.empty()) fail(path, "must not be empty");
    if (s.size() > limits_.max_string_bytes) {
      fail(path, std::to_string(s.size()) + " bytes, over the limit of " +
                     std::to_string(limits_.max_string_bytes));
    }
    return s;
  }

  std::optional<std::string> optionalString(const json& obj, const char* key) const {
    const auto it = obj.find(key);
    if (it == obj.end()) return std::nullopt;
    return string(*it, key, false);
  }

 private:
  std::string op_;
  const ProtocolLimits& limits_;
};

SubscribeOp parseSubscribe(const json& j, const Reader& r) {
  SubscribeOp op;
  const json& list = r.array(j, "subscriptions");
  std::set<std::uint32_t> ids, channels;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "subscriptions[" + std::to_string(i) + "]";
    const json& s = list[i];
    if (!s.is_object()) r.fail(path, std::string("must be an object, not ") + typeName(s));
    Subscription sub;
    sub.id = r.uint32(r.field(s, "id", path), path + ".id");
    sub.channel_id = r.uint32(r.field(s, "channelId", path), path + ".channelId");
    if (!ids.insert(sub.id).second) r.fail(path + ".id", std::to_string(sub.id) + " is used twice");
    if (!channels.insert(sub.channel_id).second) {
      r.fail(path + ".channelId",
             "channel " + std::to_string(sub.channel_id) + " is subscribed twice");
    }
    op.subscriptions.push_back(sub);
  }
  return op;
}

std::vector<std::uint32_t> idList(const json& j, const char* key, const Reader& r) {
  std::vector<std::uint32_t> out;
  const json& list = r.array(j, key);
  std::set<std::uint32_t> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = std::string(key) + "[" + std::to_string(i) + "]";
    const std::uint32_t id = r.uint32(list[i], path);
    if (!seen.insert(id).second) r.fail(path, std::to_string(id) + " appears twice");
    out.push_back(id);
  }
  return out;
}

ClientAdvertiseOp parseAdvertise(const json& j, const Reader& r) {
  ClientAdvertiseOp op;
  const json& list = r.array(j, "channels");
  std::set<std::uint32_t> ids;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "channels[" + std::to_string(i) + "]";
    const json& c = list[i];
    if (!c.is_object()) r.fail(path, std::string("must be an object, not ") + typeName(c));
    ClientChannel ch;
    ch.id = r.uint32(r.field(c, "id", path), path + ".id");
    ch.topic = r.string(r.field(c, "topic", path), path + ".topic", true);
    ch.encoding = r.string(r.field(c, "encoding", path), path + ".encoding", true);
    ch.schema_name = r.string(r.field(c, "schemaName", path), path + ".schemaName", false);
    if (!ids.insert(ch.id).second) r.fail(path + ".id", std::to_string(ch.id) + " is used twice");
    op.channels.push_back(std::move(ch));
  }
  return op;
}

GetParametersOp parseGetParameters(const json& j, const Reader& r) {
  GetParametersOp op;
  const json& list = r.array(j, "parameterNames");
  for (std::size_t i = 0; i < list.size(); ++i) {
    op.names.push_back(r.string(list[i], "parameterNames[" + std::to_string(i) + "]", true));
  }
  op.id = r.optionalString(j, "id");
  return op;
}

SetParametersOp parseSetParameters(const json& j, const Reader& r) {
  SetParametersOp op;
  const json& list = r.array(j, "parameters");
  std::set<std::string> names;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = "parameters[" + std::to_string(i) + "]";
    const json& p = list[i];
    if (!p.is_object()) r.fail(path, std::string("must be an object, not ") + typeName(p));
    Parameter param;
    param.name = r.string(r.field(p, "name", path), path + ".name", true);
    if (!names.insert(param.name).second)
      r.fail(path + ".name", "\"" + param.name + "\" is set twice");
    if (const auto t = p.find("type"); t != p.end() && !(t->is_string() && *t == "float64")) {
      r.fail(path + ".type", "only float64 is supported, got " + shown(*t));
    }
    const auto v = p.find("value");
    if (v == p.end() || v->is_null()) {
      param.value = std::monostate{};
    } else if (v->is_boolean()) {
      param.value = v->get<bool>();
    } else if (v->is_number()) {
      const double d = v->get<double>();
      // (the parser already refuses 1e400 and NaN; kept so that no other path lets one through)
      if (!std::isfinite(d)) r.fail(path + ".value", "must be a finite number, got " + shown(*v));
      param.value = d;
    } else if (v->is_string()) {
      param.value = r.string(*v, path + ".value", false);
    } else {
      r.fail(path + ".value",
             std::string("must be a number, a boolean or a string, not ") + typeName(*v));
    }
    op.parameters.push_back(std::move(param));
  }
  op.id = r.optionalString(j, "id");
  return op;
}

std::uint32_t readU32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  for (int k = 3; k >= 0; --k)
    v = (v << 8) | static_cast<std::uint8_t>(b[at + static_cast<std::size_t>(k)]);
  return v;
}

void putU32(std::string& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xffu));
}

void putU64(std::string& out, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) out.push_back(static_cast<char>((v >> (8 * k)) & 0xffu));
}

json parameterJson(const Parameter& p) {
  json j{{"name", p.name}};
  if (const auto* b = std::get_if<bool>(&p.value)) j["value"] = *b;
  if (const auto* d = std::get_if<double>(&p.value)) {
    j["value"] = *d;
    j["type"] = "float64";
  }
  if (const auto* s = std::get_if<std::string>(&p.value)) j["value"] = *s;
  return j;
}

}  // namespace

Parsed parseTextFrame(std::string_view text, const ProtocolLimits& limits) {
  Parsed out;
  if (text.size() > limits.max_text_bytes) {
    out.error = "text frame: " + std::to_string(text.size()) + " bytes, over the limit of " +
                std::to_string(limits.max_text_bytes);
    return out;
  }
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    out.error = "not JSON: syntax error at byte " + std::to_string(e.byte);
    return out;
  } catch (const json::exception&) {  // out_of_range.406: a number beyond double (1e400)
    out.error = "not JSON: a number beyond the range of a double";
    return out;
  }
  if (!j.is_object()) {
    out.error = std::string("message: must be a JSON object with an \"op\", not ") + typeName(j);
    return out;
  }
  const auto op_it = j.find("op");
  if (op_it == j.end()) {
    out.error = "message: missing \"op\"";
    return out;
  }
  if (!op_it->is_string()) {
    out.error = std::string("op: must be a string, not ") + typeName(*op_it);
    return out;
  }
  const std::string op = op_it->get<std::string>();
  const Reader r(op, limits);
  try {
    if (op == "subscribe") {
      out.message = parseSubscribe(j, r);
    } else if (op == "unsubscribe") {
      out.message = UnsubscribeOp{idList(j, "subscriptionIds", r)};
    } else if (op == "advertise") {
      out.message = parseAdvertise(j, r);
    } else if (op == "unadvertise") {
      out.message = ClientUnadvertiseOp{idList(j, "channelIds", r)};
    } else if (op == "getParameters") {
      out.message = parseGetParameters(j, r);
    } else if (op == "setParameters") {
      out.message = parseSetParameters(j, r);
    } else {
      out.error = "unknown op " + shown(*op_it) +
                  " (subscribe, unsubscribe, advertise, unadvertise, getParameters, setParameters)";
    }
  } catch (const Bad& b) {
    out.message.reset();
    out.error = b.message;
  }
  return out;
}

Parsed parseBinaryFrame(std::string_view b, const ProtocolLimits& limits) {
  Parsed out;
  if (b.empty()) {
    out.error = "binary frame: empty (no opcode)";
    return out;
  }
  if (b.size() > limits.max_binary_bytes) {
    out.error = "binary frame: " + std::to_string(b.size()) + " bytes, over the limit of " +
                std::to_string(limits.max_binary_bytes);
    return out;
  }
  const auto opcode = static_cast<std::uint8_t>(b[0]);
  if (opcode == 0x01) {
    if (b.size() < 5) {
      out.error = "client message data: " + std::to_string(b.size()) +
                  " bytes, needs at least 5 (opcode, uint32 channel id)";
      return out;
    }
    out.message = ClientMessageData{readU32(b, 1), std::string(b.substr(5))};
    return out;
  }
  if (opcode == 0x02) {
    if (b.size() < 13) {
      out.error = "service call request: " + std::to_string(b.size()) +
                  " bytes, needs at least 13 (opcode, service id, call id, encoding length)";
      return out;
    }
    const std::uint32_t length = readU32(b, 9);
    if (length > b.size() - 13) {
      out.error = "service call request: encoding length " + std::to_string(length) +
                  " runs past the frame's " + std::to_string(b.size() - 13) + " remaining bytes";
      return out;
    }
    ServiceCallRequest req;
    req.service_id = readU32(b, 1);
    req.call_id = readU32(b, 5);
    req.encoding = std::string(b.substr(13, length));
    req.payload = std::string(b.substr(13 + length));
    out.message = std::move(req);
    return out;
  }
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%02x", opcode);
  out.error = std::string("binary frame: unknown opcode ") + hex +
              " (0x01 message data, 0x02 service call)";
  return out;
}

std::string serverInfoMessage(const ServerInfo& info) {
  return dumpJson(json{{"op", "serverInfo"},
                       {"name", info.name},
                       {"capabilities", info.capabilities},
                       {"supportedEncodings", info.supported_encodings},
                       {"metadata", json::object()},
                       {"sessionId", info.session_id}});
}

std::string statusMessage(StatusLevel level, std::string_view message) {
  return dumpJson(json{
      {"op", "status"}, {"level", static_cast<int>(level)}, {"message", std::string(message)}});
}

std::string advertiseMessage(const std::vector<Channel>& channels) {
  json list = json::array();
  for (const Channel& c : channels) {
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema}});
  }
  return dumpJson(json{{"op", "advertise"}, {"channels", list}});
}

std::string unadvertiseMessage(const std::vector<std::uint32_t>& channel_ids) {
  return dumpJson(json{{"op", "unadvertise"}, {"channelIds", channel_ids}});
}

std::string advertiseServicesMessage(const std::vector<Service>& services) {
  json list = json::array();
  for (const Service& s : services) {
    list.push_back({{"id", s.id},
                    {"name", s.name},
                    {"type", s.type},
                    {"requestSchema", s.request_schema},
                    {"responseSchema", s.response_schema}});
  }
  return dumpJson(json{{"op", "advertiseServices"}, {"services", list}});
}

std::string parameterValuesMessage(const std::vector<Parameter>& parameters,
                                   const std::optional<std::string>& id) {
  json list = json::array();
  for (const Parameter& p : parameters) list.push_back(parameterJson(p));
  json j{{"op", "parameterValues"}, {"parameters", list}};
  if (id) j["id"] = *id;
  return dumpJson(j);
}

std::string serviceCallFailureMessage(std::uint32_t service_id, std::uint32_t call_id,
                                      std::string_view message) {
  return dumpJson(json{{"op", "serviceCallFailure"},
                       {"serviceId", service_id},
                       {"callId", call_id},
                       {"message", std::string(message)}});
}

std::string messageDataFrame(std::uint32_t subscription_id, std::uint64_t timestamp_ns,
                             std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(static_cast<char>(0x01));
  putU32(out, subscription_id);
  putU64(out, timestamp_ns);
  out.append(payload);
  return out;
}

std::string timeFrame(std::uint64_t timestamp_ns) {
  std::string out(1, static_cast<char>(0x02));
  putU64(out, timestamp_ns);
  return out;
}

std::string serviceCallResponseFrame(std::uint32_t service_id, std::uint32_t call_id,
                                     std::string_view encoding, std::string_view payload) {
  std::string out(1, static_cast<char>(0x03));
  putU32(out, service_id);
  putU32(out, call_id);
  putU32(out, static_cast<std::uint32_t>(encoding.size()));
  out.append(encoding);
  out.append(payload);
  return out;
}

}  // namespace gpa::api
