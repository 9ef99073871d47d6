// foxglove.websocket.v1 codec (server/onboard/api/foxglove_protocol.hpp): the client messages of
// the spec parsed into their fields; a table of bad frames, each refused with a message naming the
// op, the field and the fault; the server's messages as JSON a reader sees; the binary frames'
// bytes laid out by hand (little-endian, spec "Binary messages").
#include <gtest/gtest.h>

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "server/onboard/api/foxglove_protocol.hpp"

namespace gpa::api {
namespace {

using nlohmann::json;

// The parsed message of type T (a copy: the Parsed is usually a temporary), or a failure.
template <typename T>
T as(const Parsed& p) {
  EXPECT_TRUE(p.error.empty()) << p.error;
  if (!p.message || !std::holds_alternative<T>(*p.message)) {
    ADD_FAILURE() << "no message of the expected type";
    return T{};
  }
  return std::get<T>(*p.message);
}

std::string bytes(std::initializer_list<int> b) {
  std::string s;
  for (int v : b) s.push_back(static_cast<char>(v));
  return s;
}

TEST(FoxgloveProtocol, ParsesTheSpecsClientMessages) {
  const SubscribeOp sub = as<SubscribeOp>(parseTextFrame(
      R"({"op":"subscribe","subscriptions":[{"id":0,"channelId":3},{"id":1,"channelId":5}]})"));
  ASSERT_EQ(sub.subscriptions.size(), 2u);
  EXPECT_EQ(sub.subscriptions[1].id, 1u);
  EXPECT_EQ(sub.subscriptions[1].channel_id, 5u);

  EXPECT_EQ(
      as<UnsubscribeOp>(parseTextFrame(R"({"op":"unsubscribe","subscriptionIds":[0,4294967295]})"))
          .subscription_ids,
      (std::vector<std::uint32_t>{0u, 4294967295u}));

  const ClientAdvertiseOp adv = as<ClientAdvertiseOp>(parseTextFrame(
      R"({"op":"advertise","channels":[{"id":7,"topic":"/operator/gaze","encoding":"json","schemaName":"gpa.Gaze","extra":1}]})"));
  ASSERT_EQ(adv.channels.size(), 1u);
  EXPECT_EQ(adv.channels[0].id, 7u);
  EXPECT_EQ(adv.channels[0].topic, "/operator/gaze");
  EXPECT_EQ(adv.channels[0].encoding, "json");
  EXPECT_EQ(adv.channels[0].schema_name, "gpa.Gaze");

  EXPECT_EQ(as<ClientUnadvertiseOp>(parseTextFrame(R"({"op":"unadvertise","channelIds":[7]})"))
                .channel_ids,
            std::vector<std::uint32_t>{7u});

  const GetParametersOp get = as<GetParametersOp>(
      parseTextFrame(R"({"op":"getParameters","parameterNames":[],"id":"r1"})"));
  EXPECT_TRUE(get.names.empty());
  EXPECT_EQ(get.id, "r1");

  const SetParametersOp set = as<SetParametersOp>(parseTextFrame(
      R"({"op":"setParameters","parameters":[{"name":"/w/vis","value":100},{"name":"/b","value":true},
          {"name":"/s","value":"x"},{"name":"/u"},{"name":"/f","value":3,"type":"float64"}]})"));
  ASSERT_EQ(set.parameters.size(), 5u);
  EXPECT_EQ(std::get<double>(set.parameters[0].value), 100.0);
  EXPECT_EQ(std::get<bool>(set.parameters[1].value), true);
  EXPECT_EQ(std::get<std::string>(set.parameters[2].value), "x");
  EXPECT_TRUE(std::holds_alternative<std::monostate>(set.parameters[3].value));
  EXPECT_EQ(std::get<double>(set.parameters[4].value), 3.0);
  EXPECT_FALSE(set.id.has_value());
}

TEST(FoxgloveProtocol, ParsesBinaryClientFrames) {
  // 0x01, channel id 0x04030201, payload "{}"
  const ClientMessageData data =
      as<ClientMessageData>(parseBinaryFrame(bytes({0x01, 0x01, 0x02, 0x03, 0x04, '{', '}'})));
  EXPECT_EQ(data.channel_id, 0x04030201u);
  EXPECT_EQ(data.payload, "{}");
  EXPECT_EQ(as<ClientMessageData>(parseBinaryFrame(bytes({0x01, 9, 0, 0, 0}))).payload, "");
  // 0x02, service 2, call 0x100, encoding "json" (4), payload "{}"
  const ServiceCallRequest call = as<ServiceCallRequest>(parseBinaryFrame(
      bytes({0x02, 2, 0, 0, 0, 0, 1, 0, 0, 4, 0, 0, 0, 'j', 's', 'o', 'n', '{', '}'})));
  EXPECT_EQ(call.service_id, 2u);
  EXPECT_EQ(call.call_id, 0x100u);
  EXPECT_EQ(call.encoding, "json");
  EXPECT_EQ(call.payload, "{}");
}

// Every bad frame gets an error that names the problem; none yields a message.
TEST(FoxgloveProtocol, RefusesBadFramesNamingTheProblem) {
  ProtocolLimits small;
  small.max_text_bytes = 200;
  small.max_binary_bytes = 64;
  small.max_items = 4;
  small.max_string_bytes = 16;
  const std::vector<std::pair<std::string, std::string>> text = {
      {"", "not JSON: syntax error at byte 1"},
      {"{\"op\":", "not JSON: syntax error at byte 7"},
      {"{\"op\":\"subscribe\"} trailing", "not JSON: syntax error"},
      {"\xff\xfe", "not JSON: syntax error"},
      {"[1,2]", "message: must be a JSON object with an \"op\", not an array"},
      {"42", "message: must be a JSON object with an \"op\", not a number"},
      {"{}", "message: missing \"op\""},
      {R"({"op":3})", "op: expected a string, got 3"},
      {R"({"op":"fly"})", "unknown op \"fly\""},
      {R"({"op":"subscribe"})", "subscribe: subscriptions: missing required field"},
      {R"({"op":"subscribe","subscriptions":{}})",
       "subscribe: subscriptions: expected an array, got {}"},
      {R"({"op":"subscribe","subscriptions":[1]})",
       "subscribe: subscriptions[0]: expected an object, got 1"},
      {R"({"op":"subscribe","subscriptions":[{"channelId":1}]})",
       "subscribe: subscriptions[0].id: missing required field"},
      {R"({"op":"subscribe","subscriptions":[{"id":1}]})",
       "subscribe: subscriptions[0].channelId: missing required field"},
      {R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
       "subscribe: subscriptions[0].id: must not be negative, got -1"},
      {R"({"op":"subscribe","subscriptions":[{"id":1.5,"channelId":1}]})",
       "subscribe: subscriptions[0].id: expected an unsigned integer, got 1.5"},
      {R"({"op":"subscribe","subscriptions":[{"id":"1","channelId":1}]})",
       "subscribe: subscriptions[0].id: expected an unsigned integer, got \"1\""},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":4294967296}]})",
       "subscribe: subscriptions[0].channelId: must fit in 32 bits, got 4294967296"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1e400}]})",
       "not JSON: a number beyond the range of a double"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":NaN}]})",
       "not JSON: syntax error"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":Infinity}]})",
       "not JSON: syntax error"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":1,"channelId":2}]})",
       "subscribe: subscriptions[1].id: 1 is used twice"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2},{"id":3,"channelId":2}]})",
       "subscribe: subscriptions[1].channelId: channel 2 is subscribed twice"},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":2,"channelId":2},{"id":3,"channelId":3},{"id":4,"channelId":4},{"id":5,"channelId":5}]})",
       "subscribe: subscriptions: 5 entries, over the limit of 4"},
      {R"({"op":"unsubscribe"})", "unsubscribe: subscriptionIds: missing required field"},
      {R"({"op":"unsubscribe","subscriptionIds":[true]})",
       "unsubscribe: subscriptionIds[0]: expected an unsigned integer, got true"},
      {R"({"op":"unsubscribe","subscriptionIds":[2,2]})",
       "unsubscribe: subscriptionIds[1]: 2 appears twice"},
      {R"({"op":"advertise","channels":[{"id":1,"encoding":"json","schemaName":""}]})",
       "advertise: channels[0].topic: missing required field"},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"","encoding":"json","schemaName":""}]})",
       "advertise: channels[0].topic: must not be empty"},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/a/very/long/topic/name","encoding":"json","schemaName":""}]})",
       "advertise: channels[0].topic: 23 bytes, over the limit of 16"},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/a","encoding":null,"schemaName":""}]})",
       "advertise: channels[0].encoding: expected a string, got null"},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/a","encoding":"json","schemaName":""},{"id":1,"topic":"/b","encoding":"json","schemaName":""}]})",
       "advertise: channels[1].id: 1 is used twice"},
      {R"({"op":"unadvertise","channelIds":"7"})",
       "unadvertise: channelIds: expected an array, got \"7\""},
      {R"({"op":"getParameters"})", "getParameters: parameterNames: missing required field"},
      {R"({"op":"getParameters","parameterNames":[""]})",
       "getParameters: parameterNames[0]: must not be empty"},
      {R"({"op":"getParameters","parameterNames":[],"id":5})",
       "getParameters: id: expected a string, got 5"},
      {R"({"op":"setParameters","parameters":[{"value":1}]})",
       "setParameters: parameters[0].name: missing required field"},
      {R"({"op":"setParameters","parameters":[{"name":"/a","value":[1,2]}]})",
       "setParameters: parameters[0].value: expected a number, a boolean or a string, got [1,2]"},
      {R"({"op":"setParameters","parameters":[{"name":"/a","value":-1e999}]})",
       "not JSON: a number beyond the range of a double"},
      {R"({"op":"setParameters","parameters":[{"name":"/a","value":"QQ==","type":"byte_array"}]})",
       "setParameters: parameters[0].type: only float64 is supported, got \"byte_array\""},
      {R"({"op":"setParameters","parameters":[{"name":"/a","value":1},{"name":"/a","value":2}]})",
       "setParameters: parameters[1].name: \"/a\" is set twice"},
      {std::string(201, ' '), "text frame: 201 bytes, over the limit of 200"},
  };
  for (const auto& [frame, expected] : text) {
    const Parsed p = parseTextFrame(frame, small);
    EXPECT_FALSE(p.message.has_value()) << frame;
    EXPECT_EQ(p.error.rfind(expected, 0), 0u)
        << "frame " << frame << "\n  error    " << p.error << "\n  expected " << expected;
  }
  const std::vector<std::pair<std::string, std::string>> binary = {
      {"", "binary frame: empty (no opcode)"},
      {bytes({0x07, 1, 2}), "binary frame: unknown opcode 0x07"},
      {bytes({0x00}), "binary frame: unknown opcode 0x00"},
      {bytes({0x01, 1, 2, 3}), "client message data: 4 bytes, needs at least 5"},
      {bytes({0x02, 1, 0, 0, 0, 2, 0, 0, 0, 4, 0}),
       "service call request: 11 bytes, needs at least 13"},
      {bytes({0x02, 1, 0, 0, 0, 2, 0, 0, 0, 9, 0, 0, 0, 'j', 's'}),
       "service call request: encoding length 9 runs past the frame's 2 remaining bytes"},
      {std::string(65, '\x01'), "binary frame: 65 bytes, over the limit of 64"},
  };
  for (const auto& [frame, expected] : binary) {
    const Parsed p = parseBinaryFrame(frame, small);
    EXPECT_FALSE(p.message.has_value());
    EXPECT_EQ(p.error.rfind(expected, 0), 0u)
        << "error    " << p.error << "\n  expected " << expected;
  }
  EXPECT_GE(text.size() + binary.size(), 45u);
  // Deep nesting within the default size limit parses (and is freed) without exhausting the stack.
  const std::string deep = std::string(30000, '[') + std::string(30000, ']');
  EXPECT_EQ(parseTextFrame(deep).error,
            "message: must be a JSON object with an \"op\", not an array");
}

TEST(FoxgloveProtocol, ServerMessagesAreTheSpecsJson) {
  const json info = json::parse(
      serverInfoMessage({"gpa-server", {"clientPublish", "services"}, {"json"}, "s-42"}));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "gpa-server");
  EXPECT_EQ(info["capabilities"], json({"clientPublish", "services"}));
  EXPECT_EQ(info["supportedEncodings"], json({"json"}));
  EXPECT_EQ(info["sessionId"], "s-42");

  // A status that echoes invalid UTF-8 from a client still encodes (replacement characters).
  const json status = json::parse(statusMessage(StatusLevel::kError, "unknown op \"\xff\""));
  EXPECT_EQ(status["op"], "status");
  EXPECT_EQ(status["level"], 2);
  EXPECT_EQ(status["message"].get<std::string>().rfind("unknown op \"", 0), 0u);

  const json adv =
      json::parse(advertiseMessage({{3, "/fpv/image", "json", "foxglove.CompressedImage", "{}"}}));
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 1u);
  EXPECT_EQ(adv["channels"][0]["id"], 3);
  EXPECT_EQ(adv["channels"][0]["topic"], "/fpv/image");
  EXPECT_EQ(adv["channels"][0]["encoding"], "json");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "foxglove.CompressedImage");
  EXPECT_EQ(adv["channels"][0]["schema"], "{}");

  EXPECT_EQ(json::parse(unadvertiseMessage({1, 2})),
            json::parse(R"({"op":"unadvertise","channelIds":[1,2]})"));
  const json services =
      json::parse(advertiseServicesMessage({{1, "/session/start", "gpa.Start", "{}", "{}"}}));
  EXPECT_EQ(services["services"][0]["name"], "/session/start");
  EXPECT_EQ(services["services"][0]["requestSchema"], "{}");
  const json values = json::parse(
      parameterValuesMessage({{"/a", 1.5}, {"/b", true}, {"/c", std::string("x")}}, "r1"));
  EXPECT_EQ(values["op"], "parameterValues");
  EXPECT_EQ(values["id"], "r1");
  EXPECT_EQ(values["parameters"][0], json::parse(R"({"name":"/a","value":1.5,"type":"float64"})"));
  EXPECT_EQ(values["parameters"][1], json::parse(R"({"name":"/b","value":true})"));
  const json failure = json::parse(serviceCallFailureMessage(4, 9, "no such scenario"));
  EXPECT_EQ(
      failure,
      json::parse(
          R"({"op":"serviceCallFailure","serviceId":4,"callId":9,"message":"no such scenario"})"));
}

TEST(FoxgloveProtocol, BinaryServerFramesAreLittleEndian) {
  EXPECT_EQ(messageDataFrame(0x0a0b0c0d, 0x0102030405060708ull, "hi"),
            bytes({0x01, 0x0d, 0x0c, 0x0b, 0x0a, 0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x01,
                   'h', 'i'}));
  EXPECT_EQ(timeFrame(1), bytes({0x02, 1, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(serviceCallResponseFrame(1, 2, "json", "{}"),
            bytes({0x03, 1, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0, 'j', 's', 'o', 'n', '{', '}'}));
  // What a client sends comes back out as the same fields.
  const std::string request =
      bytes({0x02, 1, 0, 0, 0, 2, 0, 0, 0, 4, 0, 0, 0, 'j', 's', 'o', 'n', '{', '}'});
  const ServiceCallRequest r = as<ServiceCallRequest>(parseBinaryFrame(request));
  EXPECT_EQ(serviceCallResponseFrame(r.service_id, r.call_id, r.encoding, r.payload).substr(1),
            request.substr(1));
}

}  // namespace
}  // namespace gpa::api
