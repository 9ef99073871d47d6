#include "hardware/mavlink/transport.hpp"

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/udp.hpp>
#include <boost/asio/serial_port.hpp>
#include <boost/asio/write.hpp>
#include <charconv>
#include <functional>
#include <optional>

namespace gpa::mavlink {

namespace asio = boost::asio;
using asio::ip::udp;

namespace {

[[noreturn]] void fail(std::string_view uri, const std::string& what) {
  throw TransportError(std::string(uri) + ": " + what);
}

template <typename T>
std::optional<T> parseNumber(std::string_view text) {
  T value{};
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return value;
}

// Runs one asynchronous read started by `start` for at most `timeout`; returns the bytes read.
template <typename Start>
std::size_t runFor(asio::io_context& io, std::chrono::milliseconds timeout, Start start,
                   const std::function<void()>& cancel, const std::string& what) {
  boost::system::error_code error;
  std::size_t n = 0;
  bool done = false;
  start([&](const boost::system::error_code& e, std::size_t bytes) {
    error = e;
    n = bytes;
    done = true;
  });
  io.restart();
  io.run_for(timeout);
  if (!done) {
    cancel();
    io.restart();
    io.run();
  }
  if (error && error != asio::error::operation_aborted && error != asio::error::message_size)
    throw TransportError(what + ": " + error.message());
  return error ? 0 : n;
}

class UdpTransport final : public Transport {
 public:
  UdpTransport(const TransportUri& uri, std::string_view text)
      : in_(uri.kind == TransportUri::Kind::kUdpIn), socket_(io_) {
    boost::system::error_code e;
    const asio::ip::address address = asio::ip::make_address(uri.host, e);
    if (e) fail(text, "'" + uri.host + "' is not an IP address");
    const udp::endpoint endpoint(address, uri.port);
    socket_.open(endpoint.protocol(), e);
    if (e) fail(text, "cannot open a UDP socket: " + e.message());
    if (in_) {
      socket_.bind(endpoint, e);
      if (e) fail(text, "cannot bind: " + e.message());
    } else {
      // An ephemeral port, on loopback when the peer is there (nothing else can reach it then).
      const asio::ip::address local =
          address.is_loopback()
              ? address
              : (address.is_v4() ? asio::ip::address(asio::ip::address_v4::any())
                                 : asio::ip::address(asio::ip::address_v6::any()));
      socket_.bind(udp::endpoint(local, 0), e);
      if (e) fail(text, "cannot bind an ephemeral port: " + e.message());
      peer_ = endpoint;
    }
    name_ = std::string(text);
  }

  bool send(std::span<const std::uint8_t> bytes) override {
    if (!peer_) return false;
    boost::system::error_code e;
    socket_.send_to(asio::buffer(bytes.data(), bytes.size()), *peer_, 0, e);
    // A peer that has gone (ICMP port unreachable on loopback) is not a broken link: keep trying.
    if (e && e != asio::error::connection_refused) throw TransportError(name_ + ": " + e.message());
    return true;
  }

  std::vector<std::uint8_t> receive(std::chrono::milliseconds timeout) override {
    buffer_.resize(65536);
    udp::endpoint from;
    const std::size_t n = runFor(
        io_, timeout,
        [&](auto handler) { socket_.async_receive_from(asio::buffer(buffer_), from, handler); },
        [&] { socket_.cancel(); }, name_);
    if (n == 0) return {};
    if (in_) peer_ = from;  // answer whoever spoke last
    return {buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n)};
  }

  std::string describe() const override {
    boost::system::error_code e;
    const udp::endpoint local = socket_.local_endpoint(e);
    std::string out = "udp " + local.address().to_string() + ":" + std::to_string(local.port());
    if (peer_) {
      out += (in_ ? " <- " : " -> ") + peer_->address().to_string() + ":" +
             std::to_string(peer_->port());
    } else {
      out += " (waiting for the peer to speak)";
    }
    return out;
  }
  std::uint16_t localPort() const override {
    boost::system::error_code e;
    return socket_.local_endpoint(e).port();
  }
  bool hasPeer() const override { return peer_.has_value(); }

 private:
  bool in_;
  asio::io_context io_;
  udp::socket socket_;
  std::optional<udp::endpoint> peer_;
  std::vector<std::uint8_t> buffer_;
  std::string name_;
};

class SerialTransport final : public Transport {
 public:
  SerialTransport(const TransportUri& uri, std::string_view text)
      : port_(io_), device_(uri.device), baud_(uri.baud), name_(text) {
    boost::system::error_code e;
    port_.open(uri.device, e);
    if (e) fail(text, "cannot open " + uri.device + ": " + e.message());
    using sp = asio::serial_port_base;
    port_.set_option(sp::baud_rate(uri.baud), e);
    if (e) fail(text, "cannot set " + std::to_string(uri.baud) + " baud: " + e.message());
    port_.set_option(sp::character_size(8), e);
    if (!e) port_.set_option(sp::parity(sp::parity::none), e);
    if (!e) port_.set_option(sp::stop_bits(sp::stop_bits::one), e);
    if (!e) port_.set_option(sp::flow_control(sp::flow_control::none), e);
    if (e) fail(text, "cannot set 8N1 without flow control: " + e.message());
  }

  bool send(std::span<const std::uint8_t> bytes) override {
    boost::system::error_code e;
    asio::write(port_, asio::buffer(bytes.data(), bytes.size()), e);
    if (e) throw TransportError(name_ + ": " + e.message());
    return true;
  }
  std::vector<std::uint8_t> receive(std::chrono::milliseconds timeout) override {
    buffer_.resize(4096);
    const std::size_t n = runFor(
        io_, timeout, [&](auto handler) { port_.async_read_some(asio::buffer(buffer_), handler); },
        [&] { port_.cancel(); }, name_);
    return {buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n)};
  }
  std::string describe() const override {
    return "serial " + device_ + " " + std::to_string(baud_);
  }
  std::uint16_t localPort() const override { return 0; }
  bool hasPeer() const override { return true; }

 private:
  asio::io_context io_;
  asio::serial_port port_;
  std::string device_;
  unsigned baud_;
  std::vector<std::uint8_t> buffer_;
  std::string name_;
};

}  // namespace

TransportUri parseTransportUri(std::string_view uri) {
  TransportUri out;
  std::string_view rest;
  if (uri.starts_with("udpin://")) {
    out.kind = TransportUri::Kind::kUdpIn;
    rest = uri.substr(8);
  } else if (uri.starts_with("udpout://")) {
    out.kind = TransportUri::Kind::kUdpOut;
    rest = uri.substr(9);
  } else if (uri.starts_with("serial://")) {
    out.kind = TransportUri::Kind::kSerial;
    rest = uri.substr(9);
  } else {
    fail(uri, "expected udpin://ADDR:PORT, udpout://ADDR:PORT or serial://DEVICE:BAUD");
  }
  const std::size_t colon = rest.rfind(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == rest.size())
    fail(uri,
         out.kind == TransportUri::Kind::kSerial ? "expected DEVICE:BAUD" : "expected ADDR:PORT");
  std::string_view head = rest.substr(0, colon);
  const std::string_view number = rest.substr(colon + 1);
  if (out.kind == TransportUri::Kind::kSerial) {
    const std::optional<unsigned> baud = parseNumber<unsigned>(number);
    if (!baud || *baud < 1200 || *baud > 12000000)
      fail(uri, "baud rate '" + std::string(number) + "' is not a number in 1200..12000000");
    out.device = std::string(head);
    out.baud = *baud;
    return out;
  }
  if (head.size() > 2 && head.front() == '[' && head.back() == ']')
    head = head.substr(1, head.size() - 2);  // [::1]
  const std::optional<unsigned> port = parseNumber<unsigned>(number);
  if (!port || *port > 65535)
    fail(uri, "port '" + std::string(number) + "' is not a number in 0..65535");
  if (out.kind == TransportUri::Kind::kUdpOut && *port == 0) fail(uri, "udpout needs a port");
  out.host = std::string(head);
  out.port = static_cast<std::uint16_t>(*port);
  return out;
}

std::unique_ptr<Transport> openTransport(const TransportUri& uri) {
  const std::string text =
      uri.kind == TransportUri::Kind::kSerial
          ? "serial://" + uri.device + ":" + std::to_string(uri.baud)
          : (uri.kind == TransportUri::Kind::kUdpIn ? "udpin://" : "udpout://") + uri.host + ":" +
                std::to_string(uri.port);
  if (uri.kind == TransportUri::Kind::kSerial) return std::make_unique<SerialTransport>(uri, text);
  return std::make_unique<UdpTransport>(uri, text);
}

std::unique_ptr<Transport> openTransport(std::string_view uri) {
  return openTransport(parseTransportUri(uri));
}

}  // namespace gpa::mavlink
