// A foxglove.websocket.v1 client for the gpa-server tests, written from the protocol's spec (not
// from the server's codec): it connects, keeps what serverInfo, advertise and advertiseServices
// said, subscribes by topic, advertises client channels and publishes on them (binary 0x01),
// calls services (binary 0x02, answered by 0x03 or serviceCallFailure) and splits what arrives
// into text messages and message data.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tests/common/flight_deadline.hpp"
#include "tests/common/ws_client.hpp"

namespace gpa::test {

struct Incoming {
  bool text = false;
  json message;       // text: the JSON message
  std::string topic;  // message data: the channel's topic
  std::uint64_t timestamp = 0;
  std::string payload;
  std::uint8_t opcode = 0;    // binary: 1 message data, 3 service call response
  std::uint32_t call_id = 0;  // 3: the call
};

inline void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}
inline std::uint32_t getU32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
inline std::uint64_t getU64(const std::string& s, std::size_t at) {
  return static_cast<std::uint64_t>(getU32(s, at)) |
         (static_cast<std::uint64_t>(getU32(s, at + 4)) << 32);
}

class FoxgloveClient {
 public:
  // Connects to 127.0.0.1:port at `target` ("/" or "/?token=...") and reads serverInfo, advertise
  // and (when offered) advertiseServices.
  explicit FoxgloveClient(unsigned short port, const std::string& target = "/")
      : ws_(port, api::kSubprotocol, "", target) {
    for (int i = 0; i < 3; ++i) {
      auto in = next();
      if (!in || !in->text) break;
      const std::string op = in->message.value("op", "");
      if (op == "serverInfo") server_info = in->message;
      if (op == "advertise") {
        for (const json& c : in->message["channels"]) channels[c["topic"].get<std::string>()] = c;
      }
      if (op == "advertiseServices") {
        for (const json& s : in->message["services"]) services[s["name"].get<std::string>()] = s;
        break;
      }
    }
  }

  // The next frame (nullopt on timeout or close). Message data is labelled with its topic.
  std::optional<Incoming> next(
      std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    const std::optional<Frame> f = ws_.read(timeout);
    if (!f) return std::nullopt;
    Incoming in;
    if (f->text) {
      in.text = true;
      in.message = json::parse(f->bytes);
      return in;
    }
    if (f->bytes.empty()) return in;
    in.opcode = static_cast<std::uint8_t>(f->bytes[0]);
    if (in.opcode == 1 && f->bytes.size() >= 13) {
      const std::uint32_t sub = getU32(f->bytes, 1);
      in.timestamp = getU64(f->bytes, 5);
      in.payload = f->bytes.substr(13);
      const auto it = topic_of_sub_.find(sub);
      in.topic = it == topic_of_sub_.end() ? "" : it->second;
    } else if (in.opcode == 3 && f->bytes.size() >= 13) {
      in.call_id = getU32(f->bytes, 5);
      const std::uint32_t encoding_length = getU32(f->bytes, 9);
      in.payload = f->bytes.substr(13 + encoding_length);
    }
    return in;
  }

  // Subscribes to a topic (the test fails when the server does not advertise it).
  void subscribe(const std::string& topic) {
    const auto it = channels.find(topic);
    ASSERT_NE(it, channels.end()) << "not advertised: " << topic;
    const std::uint32_t sub = next_sub_++;
    topic_of_sub_[sub] = topic;
    sendText(json{{"op", "subscribe"},
                  {"subscriptions", {{{"id", sub}, {"channelId", it->second["id"]}}}}}
                 .dump());
  }

  // Advertises a client channel (JSON) and returns its id.
  std::uint32_t advertise(const std::string& topic, const std::string& schema_name = "") {
    const std::uint32_t id = next_channel_++;
    sendText(
        json{{"op", "advertise"},
             {"channels",
              {{{"id", id}, {"topic", topic}, {"encoding", "json"}, {"schemaName", schema_name}}}}}
            .dump());
    return id;
  }
  void publish(std::uint32_t channel, const std::string& payload) {
    std::string frame(1, '\x01');
    putU32(frame, channel);
    frame += payload;
    ws_.sendBinary(frame);
  }

  // Sends a service call; the answer comes as next() with opcode 3 or a serviceCallFailure.
  std::uint32_t sendCall(const std::string& service, const std::string& request,
                         const std::string& encoding = "json") {
    const auto it = services.find(service);
    const std::uint32_t service_id =
        it == services.end() ? 999999u : it->second["id"].get<std::uint32_t>();
    return sendCallId(service_id, request, encoding);
  }
  std::uint32_t sendCallId(std::uint32_t service_id, const std::string& request,
                           const std::string& encoding = "json") {
    const std::uint32_t call = next_call_++;
    std::string frame(1, '\x02');
    putU32(frame, service_id);
    putU32(frame, call);
    putU32(frame, static_cast<std::uint32_t>(encoding.size()));
    frame += encoding;
    frame += request;
    ws_.sendBinary(frame);
    return call;
  }
  // Calls a service and waits for its answer: ok with the response JSON, or the failure's message.
  struct CallResult {
    bool ok = false;
    json response;
    std::string error;
  };
  CallResult call(const std::string& service, const std::string& request = "{}",
                  std::chrono::milliseconds timeout = std::chrono::milliseconds(15000)) {
    const std::uint32_t id = sendCall(service, request);
    return awaitCall(id, timeout);
  }
  CallResult awaitCall(std::uint32_t id,
                       std::chrono::milliseconds timeout = std::chrono::milliseconds(15000)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      auto in = next();
      if (!in) continue;
      if (!in->text && in->opcode == 3 && in->call_id == id)
        return {true, json::parse(in->payload), ""};
      if (in->text && in->message.value("op", "") == "serviceCallFailure" &&
          in->message.value("callId", 0u) == id) {
        return {false, json(), in->message.value("message", "")};
      }
    }
    return {false, json(), "(no answer in time)"};
  }

  // Reads until a text message with this op arrives (what else comes is dropped).
  std::optional<json> untilOp(const std::string& op,
                              std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      auto in = next(std::chrono::milliseconds(1000));
      if (in && in->text && in->message.value("op", "") == op) return in->message;
    }
    return std::nullopt;
  }
  // Reads until message data of this topic arrives.
  std::optional<Incoming> untilTopic(
      const std::string& topic,
      std::chrono::milliseconds timeout = std::chrono::milliseconds(5000)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      auto in = next(std::chrono::milliseconds(1000));
      if (in && !in->text && in->opcode == 1 && in->topic == topic) return in;
    }
    return std::nullopt;
  }
  // Reads until message data of this topic arrives or the flight's deadline expires.
  std::optional<Incoming> untilTopic(const std::string& topic, FlightDeadline& deadline) {
    while (!deadline.expired()) {
      auto in = next(std::chrono::milliseconds(200));
      if (in && !in->text && in->opcode == 1 && in->topic == topic) return in;
    }
    return std::nullopt;
  }

  void sendText(const std::string& text) { ws_.sendText(text); }
  void sendBinary(const std::string& bytes) { ws_.sendBinary(bytes); }

  json server_info;
  std::map<std::string, json> channels, services;

 private:
  Client ws_;
  std::map<std::uint32_t, std::string> topic_of_sub_;
  std::uint32_t next_sub_ = 1, next_channel_ = 1, next_call_ = 1;
};

}  // namespace gpa::test
