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

  // The next frame, or nullopt when none came within `timeout` or the connection is closed. A read
  // that runs out of time stays pending for the next call: cancelling a websocket read leaves the
  // stream closed (Beast fails the stream on an aborted read), so a quiet second would end the
  // connection.
  std::optional<Frame> read(std::chrono::milliseconds timeout = std::chrono::milliseconds(3000)) {
    if (!reading_) {
      reading_ = true;
      done_.reset();
      buffer_.clear();
      ws_.async_read(buffer_, [this](beast::error_code ec, std::size_t) { done_ = ec; });
    }
    ioc_.restart();
    ioc_.run_for(timeout);
    if (!done_) return std::nullopt;  // (still reading)
    reading_ = false;
    if (*done_) return std::nullopt;
    return Frame{ws_.got_text(), beast::buffers_to_string(buffer_.data())};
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
  beast::flat_buffer buffer_;              // the pending read's
  std::optional<beast::error_code> done_;  // its outcome, once it has one
  bool reading_ = false;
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
