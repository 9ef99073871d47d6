// The API server (server/onboard/api/api_server.hpp) in process on an ephemeral loopback port,
// driven by a Beast client as Foxglove's would: the handshake (subprotocol echoed, serverInfo,
// advertise), subscribe and the binary message data it brings, bad messages answered by status
// errors with the connection still serving, a client that never reads while another keeps
// receiving, and HTTP (/healthz, the console's files, traversal refused, methods).
#include <gtest/gtest.h>
#include <unistd.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/onboard/api/api_server.hpp"
#include "tests/common/ws_client.hpp"

namespace gpa::api {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
using nlohmann::json;
using test::Client;
using test::Frame;
using test::httpGet;

// A web root of the test's own: an index.html of known content, and a file beside the root that
// no request may reach.
std::filesystem::path makeWebRoot() {
  const std::filesystem::path root =
      std::filesystem::temp_directory_path() / ("gpa_api_web_" + std::to_string(::getpid()));
  std::filesystem::create_directories(root);
  std::ofstream(root / "index.html") << "<!doctype html><html><body>console</body></html>";
  std::ofstream(root.parent_path() / ("gpa_api_secret_" + std::to_string(::getpid()))) << "key";
  return root;
}

class ApiServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ApiServerConfig c;
    c.port = 0;
    c.web_root = makeWebRoot();
    c.max_queued_frames = 8;
    server_.emplace(c);
    state_ =
        server_->addChannel("/vehicle/state", "json", "gpa.VehicleState", "{\"type\":\"object\"}");
    image_ = server_->addChannel("/fpv/image", "json", "foxglove.CompressedImage",
                                 "{\"type\":\"object\"}");
    events_ = server_->addChannel("/session/events", "json", "gpa.SessionEvent",
                                  "{\"type\":\"object\"}", false, true);
    server_->start();
  }
  void TearDown() override { server_->stop(); }

  std::optional<ApiServer> server_;
  std::uint32_t state_ = 0, image_ = 0, events_ = 0;
};

// Reads frames until a text frame with this op arrives (data frames may interleave).
json untilOp(Client& c, const std::string& op) {
  for (int i = 0; i < 50; ++i) {
    const std::optional<Frame> f = c.read();
    if (!f) break;
    if (f->text) {
      json j = json::parse(f->bytes);
      if (j["op"] == op) return j;
    }
  }
  ADD_FAILURE() << "no " << op;
  return {};
}

TEST_F(ApiServerTest, HandshakeEchoesTheSubprotocolThenServerInfoAndAdvertise) {
  ASSERT_GT(server_->port(), 0);
  Client c(server_->port());
  EXPECT_EQ(c.response()[http::field::sec_websocket_protocol], kSubprotocol);
  const json info = c.readJson();
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "gpa-server");
  EXPECT_EQ(info["sessionId"], server_->sessionId());
  const json adv = c.readJson();
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 3u);
  EXPECT_EQ(adv["channels"][0]["topic"], "/vehicle/state");
  EXPECT_EQ(adv["channels"][1]["schemaName"], "foxglove.CompressedImage");
  EXPECT_EQ(adv["channels"][1]["id"], image_);
  EXPECT_EQ(adv["channels"][2]["topic"], "/session/events");
  // A second server has another session id.
  ApiServerConfig other;
  other.port = 0;
  ApiServer second(other);
  second.start();
  EXPECT_NE(second.sessionId(), server_->sessionId());
  second.stop();
}

TEST_F(ApiServerTest, UpgradesWithoutTheSubprotocolOrFromAForeignOriginAreRefused) {
  EXPECT_THROW(Client(server_->port(), ""), boost::system::system_error);
  EXPECT_THROW(Client(server_->port(), "other.protocol"), boost::system::system_error);
  EXPECT_THROW(Client(server_->port(), kSubprotocol, "http://evil.example"),
               boost::system::system_error);
  Client own(server_->port(), kSubprotocol, "http://127.0.0.1:" + std::to_string(server_->port()));
  EXPECT_EQ(own.readJson()["op"], "serverInfo");
  Client foxglove(server_->port(), std::string("x, ") + kSubprotocol, "https://app.foxglove.dev");
  EXPECT_EQ(foxglove.readJson()["op"], "serverInfo");
}

TEST_F(ApiServerTest, SubscribersReceiveBinaryMessageDataOnlyForTheirChannels) {
  Client c(server_->port());
  untilOp(c, "advertise");
  c.sendText(R"({"op":"subscribe","subscriptions":[{"id":42,"channelId":)" +
             std::to_string(state_) + "}]}");
  std::this_thread::sleep_for(
      std::chrono::milliseconds(100));  // the subscribe is handled before the publish
  server_->publish(image_, 5, "{\"not\":\"subscribed\"}");
  server_->publish(state_, 0x0102030405060708ull, "{\"speed\":1.5}");
  const std::optional<Frame> f = c.read();
  ASSERT_TRUE(f);
  ASSERT_FALSE(f->text);
  ASSERT_EQ(f->bytes.size(), 13u + 13u);
  EXPECT_EQ(f->bytes[0], '\x01');
  EXPECT_EQ(f->bytes.substr(1, 4), std::string("\x2a\0\0\0", 4));  // subscription 42
  EXPECT_EQ(f->bytes.substr(5, 8),
            std::string("\x08\x07\x06\x05\x04\x03\x02\x01", 8));  // timestamp, LE
  EXPECT_EQ(f->bytes.substr(13), "{\"speed\":1.5}");
  // unsubscribed: nothing more arrives
  c.sendText(R"({"op":"unsubscribe","subscriptionIds":[42]})");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server_->publish(state_, 6, "{}");
  EXPECT_FALSE(c.read(std::chrono::milliseconds(300)));
  // A quiet read ends nothing: subscribed again, the same connection gets the next message.
  c.sendText(R"({"op":"subscribe","subscriptions":[{"id":43,"channelId":)" +
             std::to_string(state_) + "}]}");
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  server_->publish(state_, 7, "{\"speed\":2.5}");
  const std::optional<Frame> again = c.read();
  ASSERT_TRUE(again) << "the connection ended after a read timed out";
  EXPECT_EQ(again->bytes.substr(1, 4), std::string("\x2b\0\0\0", 4));  // subscription 43
  EXPECT_EQ(again->bytes.substr(13), "{\"speed\":2.5}");
}

TEST_F(ApiServerTest, BadMessagesGetStatusErrorsAndTheConnectionServesOn) {
  Client c(server_->port());
  untilOp(c, "advertise");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"not json", "not JSON"},
      {R"({"op":"fly"})", "unknown op \"fly\""},
      {R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})",
       "subscribe: subscriptions[0].channelId: no channel 99"},
      {R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})",
       "subscribe: subscriptions[0].id: must not be negative"},
      {R"({"op":"unsubscribe","subscriptionIds":[7]})",
       "unsubscribe: subscriptionIds[0]: no subscription 7"},
      {R"({"op":"advertise","channels":[{"id":1,"topic":"/operator/gaze","encoding":"json","schemaName":"g"}]})",
       "advertise: this server does not offer clientPublish"},
      {R"({"op":"getParameters","parameterNames":[]})",
       "getParameters: this server does not offer parameters"},
      {std::string(70000, '{'), "text frame: 70000 bytes, over the limit of 65536"},
  };
  for (const auto& [message, expected] : bad) {
    c.sendText(message);
    const json status = untilOp(c, "status");
    EXPECT_EQ(status["level"], 2);
    EXPECT_EQ(status["message"].get<std::string>().rfind(expected, 0), 0u)
        << status["message"] << " for " << message.substr(0, 80);
  }
  c.sendBinary(std::string("\x07garbage", 8));
  EXPECT_EQ(untilOp(c, "status")["message"].get<std::string>().rfind(
                "binary frame: unknown opcode 0x07", 0),
            0u);
  c.sendBinary(std::string("\x01\x01\x00\x00\x00{}", 7));
  EXPECT_EQ(untilOp(c, "status")["message"],
            "client message data: this server does not offer clientPublish");
  // A subscription twice: the second refused, the first kept.
  const std::string sub =
      R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":)" + std::to_string(state_) + "}]}";
  c.sendText(sub);
  c.sendText(sub);
  EXPECT_EQ(untilOp(c, "status")["message"].get<std::string>().rfind(
                "subscribe: subscriptions[0].id: subscription 3 is already in use", 0),
            0u);
  server_->publish(state_, 1, "{\"alive\":true}");
  const std::optional<Frame> f = c.read();
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->text);
  EXPECT_EQ(f->bytes.substr(13), "{\"alive\":true}");
  EXPECT_GE(server_->stats().errors_sent, bad.size() + 3);
}

TEST_F(ApiServerTest, AClientThatNeverReadsIsBoundedAndDoesNotDelayAnother) {
  Client idle(server_->port());
  Client reader(server_->port());
  const std::string sub =
      R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" + std::to_string(image_) + "}]}";
  idle.sendText(sub);
  untilOp(reader, "advertise");
  reader.sendText(sub);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const std::string payload(256 * 1024, 'x');  // a large frame, so the idle client's socket fills
  int received = 0;
  for (int k = 0; k < 200; ++k) {
    server_->publish(image_, static_cast<std::uint64_t>(k), payload);
    if (const std::optional<Frame> f = reader.read(); f && !f->text) ++received;
  }
  EXPECT_EQ(received, 200);  // the reader got every frame while the other never read
  EXPECT_GT(server_->stats().frames_dropped, 0u);
  EXPECT_EQ(server_->stats().clients, 2u);
}

// Behind a frame still being written, a newest-wins channel's messages replace each other; an
// every-message channel's (events) all wait their turn and arrive in order.
TEST_F(ApiServerTest, EventsWaitingInAQueueAreNeverReplacedByNewerOnes) {
  Client c(server_->port());
  untilOp(c, "advertise");
  int id = 1;
  for (const std::uint32_t channel : {image_, state_, events_}) {
    c.sendText(R"({"op":"subscribe","subscriptions":[{"id":)" + std::to_string(id++) +
               R"(,"channelId":)" + std::to_string(channel) + "}]}");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  // 8 MB: more than loopback's socket buffers take, so its write is still going on while the
  // rest is queued behind it (the client reads nothing yet).
  server_->publish(image_, 1, std::string(8 * 1024 * 1024, 'x'));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  for (int k = 0; k < 5; ++k) {
    server_->publish(events_, 10 + k, "{\"event\":" + std::to_string(k) + "}");
    server_->publish(state_, 10 + k, "{\"state\":" + std::to_string(k) + "}");
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::vector<std::string> events, states;
  for (int k = 0; k < 20; ++k) {
    const std::optional<Frame> f = c.read(std::chrono::milliseconds(3000));
    if (!f) break;
    if (f->text || f->bytes.size() > 1000) continue;  // the image
    const std::string payload = f->bytes.substr(13);
    (payload.find("event") != std::string::npos ? events : states).push_back(payload);
  }
  EXPECT_EQ(events, std::vector<std::string>({"{\"event\":0}", "{\"event\":1}", "{\"event\":2}",
                                              "{\"event\":3}", "{\"event\":4}"}));
  EXPECT_EQ(states, std::vector<std::string>({"{\"state\":4}"}));  // the newest won
}

TEST_F(ApiServerTest, HttpServesHealthzTheConsoleAndRefusesTheRest) {
  const auto health = httpGet(server_->port(), "/healthz");
  EXPECT_EQ(health.result(), http::status::ok);
  EXPECT_EQ(health[http::field::content_type], "application/json");
  EXPECT_EQ(json::parse(health.body())["sessionId"], server_->sessionId());
  const auto index = httpGet(server_->port(), "/");
  EXPECT_EQ(index.result(), http::status::ok);
  EXPECT_EQ(index[http::field::content_type], "text/html; charset=utf-8");
  EXPECT_NE(index.body().find("<html"), std::string::npos);
  const auto head = httpGet(server_->port(), "/", http::verb::head);
  EXPECT_EQ(head.result(), http::status::ok);
  EXPECT_EQ(head[http::field::content_length], std::to_string(index.body().size()));
  const std::string secret = "gpa_api_secret_" + std::to_string(::getpid());
  EXPECT_EQ(httpGet(server_->port(), "/../" + secret).result(), http::status::forbidden);
  EXPECT_EQ(httpGet(server_->port(), "/%2e%2e/" + secret).result(), http::status::forbidden);
  EXPECT_EQ(httpGet(server_->port(), "/missing.js").result(), http::status::not_found);
  EXPECT_EQ(httpGet(server_->port(), "/", http::verb::post).result(),
            http::status::method_not_allowed);
}

TEST(ApiServerStart, BadAddressesAndTakenPortsAreNamed) {
  ApiServerConfig c;
  c.bind = "not-an-address";
  c.port = 0;
  ApiServer bad(c);
  try {
    bad.start();
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind("bad --bind address \"not-an-address\"", 0), 0u)
        << e.what();
  }
  ApiServerConfig a;
  a.port = 0;
  ApiServer first(a);
  first.start();
  ApiServerConfig b;
  b.port = first.port();
  ApiServer second(b);
  try {
    second.start();
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()).rfind(
                  "cannot listen on 127.0.0.1:" + std::to_string(first.port()), 0),
              0u)
        << e.what();
  }
  first.stop();
}

}  // namespace
}  // namespace gpa::api
