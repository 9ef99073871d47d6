// The byte links a MAVLink peer talks over (hardware/README.md, MAVLink), named by URI:
//   udpin://ADDR:PORT    binds ADDR:PORT and answers whoever spoke last (as a ground station or
//                        MAVSDK listens on 14540 for PX4); PORT 0 binds an ephemeral port
//   udpout://ADDR:PORT   sends to ADDR:PORT from an ephemeral port (on loopback when ADDR is a
//                        loopback address) and reads the answers
//   serial://DEVICE:BAUD a serial line (a flight controller's USB or TELEM port), 8N1, no flow
//                        control
// Boost.Asio underneath; its headers stay in transport.cpp. Not thread-safe: one thread sends and
// receives (MavlinkVehicle's).
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace gpa::mavlink {

// A URI that names no transport, or a transport that cannot be opened or fails (what() names the
// URI and the fault: "udpin://127.0.0.1:99999: port out of range").
class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TransportUri {
  enum class Kind { kUdpIn, kUdpOut, kSerial } kind = Kind::kUdpIn;
  std::string host;  // udp: an IPv4 or IPv6 address (not a name: no DNS on a drone)
  std::uint16_t port = 0;
  std::string device;  // serial
  unsigned baud = 0;   // serial
};
// Parses a URI above; TransportError naming the fault.
TransportUri parseTransportUri(std::string_view uri);

class Transport {
 public:
  virtual ~Transport() = default;
  // Sends one datagram (UDP) or writes the bytes (serial). Returns false when there is nobody to
  // send to yet (udpin before the peer spoke); throws TransportError when the link fails.
  virtual bool send(std::span<const std::uint8_t> bytes) = 0;
  // Waits up to `timeout` for bytes and returns what arrived (empty when nothing did).
  virtual std::vector<std::uint8_t> receive(std::chrono::milliseconds timeout) = 0;
  // "udp 127.0.0.1:14540 <- 127.0.0.1:37021", "serial /dev/ttyACM0 921600": for the status.
  virtual std::string describe() const = 0;
  // The local UDP port (udpin's bound one, useful with port 0); 0 for serial.
  virtual std::uint16_t localPort() const = 0;
  // Whether a peer is known (udpin: somebody spoke; udpout and serial: always).
  virtual bool hasPeer() const = 0;
};

std::unique_ptr<Transport> openTransport(const TransportUri& uri);
std::unique_ptr<Transport> openTransport(std::string_view uri);

}  // namespace gpa::mavlink
