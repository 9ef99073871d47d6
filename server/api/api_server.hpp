// The API server: HTTP and foxglove.websocket.v1 on one port, on Boost.Beast (modelled on the
// Boost 1.74 examples advanced_server and websocket chat-multi, with their unbounded queues
// bounded). Beast stays inside api_server.cpp (a pimpl), so this header is cheap to include.
//
// HTTP: GET/HEAD /healthz (JSON status and the session id), the files of the web root
// (static_files.hpp: no way out of it), 405 for other methods. WebSocket: an upgrade that offers
// the subprotocol foxglove.websocket.v1 gets it echoed, then serverInfo (with a session id that
// changes on every start) and one advertise of the channels; an upgrade without it, or from an
// Origin that is neither the server's own host nor allowed, is refused. Each client's subscribe
// and unsubscribe are kept per connection; publish() fans a message out to the subscribers as
// binary message data frames. Every malformed or unsupported message is answered with a status
// error naming the problem, and the connection goes on.
//
// Queues: per client at most max_queued_frames outgoing frames; a new message on a channel
// replaces one of the same channel still waiting (newest wins), and when the queue is full the
// oldest data frame is dropped, so a client that never reads costs a bounded amount of memory and
// never delays another. One I/O thread; publish() and stop() may be called from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "server/api/foxglove_protocol.hpp"

namespace gpa::api {

struct ApiServerConfig {
  std::string bind = "127.0.0.1";
  unsigned short port = 8080;  // 0: any free port (see ApiServer::port())
  std::filesystem::path web_root;
  std::string name = "gpa-server";
  ProtocolLimits limits;
  std::size_t max_queued_frames = 64;  // per client
  // Origins a browser page may connect from besides the server's own (Foxglove's web app).
  std::vector<std::string> allowed_origins = {"https://app.foxglove.dev", "https://studio.foxglove.dev"};
};

struct ApiServerStats {
  std::size_t clients = 0;          // WebSocket connections open now
  std::size_t frames_dropped = 0;   // outgoing data frames dropped (replaced or over the queue bound)
  std::size_t errors_sent = 0;      // status errors answered to bad messages
};

class ApiServer {
 public:
  explicit ApiServer(ApiServerConfig config);
  ~ApiServer();
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  // A server channel, advertised to every client that connects after start(). Before start() only.
  std::uint32_t addChannel(const std::string& topic, const std::string& encoding, const std::string& schema_name,
                           const std::string& schema);
  // Binds and listens (throws std::runtime_error naming the address and the reason), then serves
  // on its own thread.
  void start();
  unsigned short port() const;  // the bound port (after start)
  const std::string& sessionId() const;
  // Sends one message of a channel to its subscribers (any thread; each subscriber's
  // queue gets its own frame of it).
  void publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload);
  ApiServerStats stats() const;
  // Closes the listener and every connection and joins the I/O thread (idempotent).
  void stop();

  struct Impl;  // (opaque: api_server.cpp's sessions use it)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpa::api
