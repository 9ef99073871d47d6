#include "server/onboard/api/foxglove_protocol.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "hardware/json/field_reader.hpp"

namespace gpa::api {
namespace {

using fields::Field;
using fields::FieldError;
using nlohmann::json;

// Client input may hold invalid UTF-8; what we echo of it must not make dump() throw.
std::string dumpJson(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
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

// The readers of one op's fields; a FieldError becomes "<op>: <path>: <what>" in parseTextFrame.
class Reader {
 public:
  explicit Reader(const ProtocolLimits& limits) : limits_(limits) {}

  // A list of the op, at most max_items long.
  Field list(const Field& op, const char* key) const {
    const Field l = op[key];
    l.size(0, limits_.max_items);
    return l;
  }
  std::string string(const Field& f, bool non_empty) const {
    return non_empty ? f.nonEmptyString(limits_.max_string_bytes)
                     : f.string(limits_.max_string_bytes);
  }
  std::optional<std::string> optionalString(const Field& op, const char* key) const {
    const auto f = op.find(key);
    if (!f) return std::nullopt;
    return string(*f, false);
  }

 private:
  const ProtocolLimits& limits_;
};

SubscribeOp parseSubscribe(const Field& j, const Reader& r) {
  SubscribeOp op;
  std::set<std::uint32_t> ids, channels;
  r.list(j, "subscriptions").each([&](const Field& s) {
    s.object();
    Subscription sub;
    sub.id = s["id"].uint32();
    sub.channel_id = s["channelId"].uint32();
    if (!ids.insert(sub.id).second) s["id"].fail(std::to_string(sub.id) + " is used twice");
    if (!channels.insert(sub.channel_id).second) {
      s["channelId"].fail("channel " + std::to_string(sub.channel_id) + " is subscribed twice");
    }
    op.subscriptions.push_back(sub);
  });
  return op;
}

std::vector<std::uint32_t> idList(const Field& j, const char* key, const Reader& r) {
  std::vector<std::uint32_t> out;
  std::set<std::uint32_t> seen;
  r.list(j, key).each([&](const Field& e) {
    const std::uint32_t id = e.uint32();
    if (!seen.insert(id).second) e.fail(std::to_string(id) + " appears twice");
    out.push_back(id);
  });
  return out;
}

ClientAdvertiseOp parseAdvertise(const Field& j, const Reader& r) {
  ClientAdvertiseOp op;
  std::set<std::uint32_t> ids;
  r.list(j, "channels").each([&](const Field& c) {
    c.object();
    ClientChannel ch;
    ch.id = c["id"].uint32();
    ch.topic = r.string(c["topic"], true);
    ch.encoding = r.string(c["encoding"], true);
    ch.schema_name = r.string(c["schemaName"], false);
    if (!ids.insert(ch.id).second) c["id"].fail(std::to_string(ch.id) + " is used twice");
    op.channels.push_back(std::move(ch));
  });
  return op;
}

GetParametersOp parseGetParameters(const Field& j, const Reader& r) {
  GetParametersOp op;
  r.list(j, "parameterNames").each([&](const Field& n) { op.names.push_back(r.string(n, true)); });
  op.id = r.optionalString(j, "id");
  return op;
}

SetParametersOp parseSetParameters(const Field& j, const Reader& r) {
  SetParametersOp op;
  std::set<std::string> names;
  r.list(j, "parameters").each([&](const Field& p) {
    p.object();
    Parameter param;
    param.name = r.string(p["name"], true);
    if (!names.insert(param.name).second) p["name"].fail("\"" + param.name + "\" is set twice");
    if (const auto t = p.find("type"); t && !(t->isString() && t->value() == "float64")) {
      t->fail("only float64 is supported, got " + t->shown());
    }
    const auto v = p.find("value");
    if (!v || v->isNull()) {
      param.value = std::monostate{};
    } else if (v->isBoolean()) {
      param.value = v->boolean();
    } else if (v->isNumber()) {
      // (the JSON parser already refuses 1e400 and NaN; number() refuses them on any other path)
      param.value = v->number();
    } else if (v->isString()) {
      param.value = r.string(*v, false);
    } else {
      v->expected("a number, a boolean or a string");
    }
    op.parameters.push_back(std::move(param));
  });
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
  const Field root(j);
  if (!root.has("op")) {
    out.error = "message: missing \"op\"";
    return out;
  }
  std::string op;
  try {
    op = root["op"].string();
  } catch (const FieldError& e) {
    out.error = e.what();
    return out;
  }
  const Reader r(limits);
  try {
    if (op == "subscribe") {
      out.message = parseSubscribe(root, r);
    } else if (op == "unsubscribe") {
      out.message = UnsubscribeOp{idList(root, "subscriptionIds", r)};
    } else if (op == "advertise") {
      out.message = parseAdvertise(root, r);
    } else if (op == "unadvertise") {
      out.message = ClientUnadvertiseOp{idList(root, "channelIds", r)};
    } else if (op == "getParameters") {
      out.message = parseGetParameters(root, r);
    } else if (op == "setParameters") {
      out.message = parseSetParameters(root, r);
    } else {
      out.error = "unknown op " + root["op"].shown() +
                  " (subscribe, unsubscribe, advertise, unadvertise, getParameters, setParameters)";
    }
  } catch (const FieldError& e) {
    out.message.reset();
    out.error = op + ": " + e.what();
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
