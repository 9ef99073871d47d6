// The foxglove.websocket.v1 protocol (Foxglove's ws-protocol spec, docs/spec.md), as pure
// functions: what a client sends, parsed into typed messages with an error naming the problem for
// anything else, and what the server sends, encoded. No sockets here (the Beast server frames
// and routes these); nlohmann-json stays inside the .cpp. Hand-written: there is no C++ package
// of the protocol in Debian (the server side of Foxglove's libraries is TypeScript and C++ SDKs
// outside our package sources).
//
// Text frames are JSON objects with an "op"; binary frames start with a one-byte opcode, integers
// little-endian. Client ops understood: subscribe, unsubscribe, advertise (client channels),
// unadvertise, getParameters, setParameters; binary: client message data (0x01), service call
// request (0x02). Everything else (other ops, wrong types, ids outside uint32, NaN, oversized
// frames, trailing garbage) is refused with a message of the form "<op>: <field>: <what>".
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace gpa::api {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct ProtocolLimits {
  std::size_t max_text_bytes = 64 * 1024;      // a control message larger than this is refused
  std::size_t max_binary_bytes = 1024 * 1024;  // a client message data or service call frame
  std::size_t max_items = 256;                 // entries of one subscribe / advertise / ... list
  std::size_t max_string_bytes = 4096;         // a topic, a schema name, a parameter name
};

// ---- What a client sends ----------------------------------------------------------------------

struct Subscription {
  std::uint32_t id = 0;          // chosen by the client
  std::uint32_t channel_id = 0;  // a server channel
};
struct SubscribeOp {
  std::vector<Subscription> subscriptions;
};
struct UnsubscribeOp {
  std::vector<std::uint32_t> subscription_ids;
};
struct ClientChannel {
  std::uint32_t id = 0;  // chosen by the client
  std::string topic, encoding, schema_name;
};
struct ClientAdvertiseOp {
  std::vector<ClientChannel> channels;
};
struct ClientUnadvertiseOp {
  std::vector<std::uint32_t> channel_ids;
};
// A parameter value as the protocol allows it (arrays and nested objects are not used here and
// are refused by name).
using ParameterValue = std::variant<std::monostate, bool, double, std::string>;  // monostate: unset
struct Parameter {
  std::string name;
  ParameterValue value;
};
struct GetParametersOp {
  std::vector<std::string> names;  // empty: all
  std::optional<std::string> id;
};
struct SetParametersOp {
  std::vector<Parameter> parameters;
  std::optional<std::string> id;
};
struct ClientMessageData {  // binary 0x01
  std::uint32_t channel_id = 0;
  std::string payload;
};
struct ServiceCallRequest {  // binary 0x02
  std::uint32_t service_id = 0, call_id = 0;
  std::string encoding, payload;
};

using ClientMessage =
    std::variant<SubscribeOp, UnsubscribeOp, ClientAdvertiseOp, ClientUnadvertiseOp,
                 GetParametersOp, SetParametersOp, ClientMessageData, ServiceCallRequest>;

// One parsed frame: the message, or (message empty) what was wrong with it.
struct Parsed {
  std::optional<ClientMessage> message;
  std::string error;
};
Parsed parseTextFrame(std::string_view text, const ProtocolLimits& limits = {});
Parsed parseBinaryFrame(std::string_view bytes, const ProtocolLimits& limits = {});

// ---- What the server sends --------------------------------------------------------------------

enum class StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };

struct ServerInfo {
  std::string name;
  std::vector<std::string> capabilities;         // e.g. clientPublish, services, parameters, time
  std::vector<std::string> supported_encodings;  // for client publishing and services ("json")
  std::string session_id;                        // changes on every server start
};
struct Channel {
  std::uint32_t id = 0;
  std::string topic, encoding, schema_name, schema;  // schema: for json, a JSON Schema text
};
struct Service {
  std::uint32_t id = 0;
  std::string name, type, request_schema, response_schema;
};

std::string serverInfoMessage(const ServerInfo& info);
std::string statusMessage(StatusLevel level, std::string_view message);
std::string advertiseMessage(const std::vector<Channel>& channels);
std::string unadvertiseMessage(const std::vector<std::uint32_t>& channel_ids);
std::string advertiseServicesMessage(const std::vector<Service>& services);
std::string parameterValuesMessage(const std::vector<Parameter>& parameters,
                                   const std::optional<std::string>& id);
std::string serviceCallFailureMessage(std::uint32_t service_id, std::uint32_t call_id,
                                      std::string_view message);
// Binary frames.
std::string messageDataFrame(std::uint32_t subscription_id, std::uint64_t timestamp_ns,
                             std::string_view payload);
std::string timeFrame(std::uint64_t timestamp_ns);
std::string serviceCallResponseFrame(std::uint32_t service_id, std::uint32_t call_id,
                                     std::string_view encoding, std::string_view payload);

}  // namespace gpa::api
