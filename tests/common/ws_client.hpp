// A foxglove.websocket.v1 test client on Boost.Beast (what the API tests speak to gpa-server
// with), and a one-shot HTTP GET. Every read has a timeout, so a hang fails a test instead of
// blocking it.
#pragma once

#include <gtest/gtest.h>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "server/onboard/api/foxglove_protocol.hpp"

namespace gpa::test {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using nlohmann::json;

struct Frame {
  bool text = false;
  std::string bytes;
};

// A client connection with a timeout on every read (a hang fails the test instead of blocking it).
class Client {
 public:
  Client(unsigned short port, const std::string& subprotocol = api::kSubprotocol,
         const std::string& origin = "", const std::string& target = "/")
      : ws_(ioc_) {
    tcp::resolver resolver(ioc_);
    beast::get_lowest_layer(ws_).connect(resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.set_option(
        websocket::stream_base::decorator([subprotocol, origin](websocket::request_type& req) {
          if (!subprotocol.empty()) req.set(http::field::sec_websocket_protocol, subprotocol);
          if (!origin.empty()) req.set(http::field::origin, origin);
        }));
    ws_.handshake(response_, "127.0.0.1:" + std::to_string(port), target);
  }
  const websocket::response_type& response() const { return response_; }

  std::optional<Frame> read(std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    beast::flat_buffer buffer;
    std::optional<beast::error_code> done;
    ws_.async_read(buffer, [&](beast::error_code ec, std::size_t) { done = ec; });
    ioc_.restart();
    ioc_.run_for(timeout);
    if (!done) {
      beast::get_lowest_layer(ws_).cancel();
      ioc_.restart();
      ioc_.run();  // let the cancelled read finish
      return std::nullopt;
    }
    if (*done) return std::nullopt;
    return Frame{ws_.got_text(), beast::buffers_to_string(buffer.data())};
  }
  json readJson() {
    const std::optional<Frame> f = read();
    EXPECT_TRUE(f && f->text) << "expected a text frame";
    return f && f->text ? json::parse(f->bytes) : json();
  }
  void sendText(const std::string& text) {
    ws_.text(true);
    ws_.write(net::buffer(text));
  }
  void sendBinary(const std::string& bytes) {
    ws_.binary(true);
    ws_.write(net::buffer(bytes));
  }

 private:
  net::io_context ioc_;
  websocket::stream<beast::tcp_stream> ws_;
  websocket::response_type response_;
};

inline http::response<http::string_body> httpGet(unsigned short port, const std::string& target,
                                                 http::verb verb = http::verb::get) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  tcp::resolver resolver(ioc);
  stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::string_body> req{verb, target, 11};
  req.set(http::field::host, "127.0.0.1");
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response_parser<http::string_body> parser;
  parser.skip(verb == http::verb::head);
  http::read(stream, buffer, parser);
  return parser.release();
}

}  // namespace gpa::test
