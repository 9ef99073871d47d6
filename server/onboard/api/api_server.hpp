// The API server: HTTP and foxglove.websocket.v1 on one port, on Boost.Beast (modelled on the
// Boost 1.74 examples advanced_server and websocket chat-multi, with their unbounded queues
// bounded). Beast stays behind a pimpl in server/onboard/api's seams (listener, http_session,
// websocket_session, shared_state: see shared_state.hpp), so this header is cheap to include.
//
// HTTP: GET/HEAD /healthz (JSON status and the session id), the application's routes
// (addHttpRoute), the files of the web root
// (static_files.hpp: no way out of it), 405 for other methods. WebSocket: an upgrade that offers
// the subprotocol foxglove.websocket.v1 gets it echoed, then serverInfo (with a session id that
// changes on every start) and one advertise of the channels; an upgrade without it, or from an
// Origin that is neither the server's own host nor allowed, is refused. Each client's subscribe
// and unsubscribe are kept per connection; publish() fans a message out to the subscribers as
// binary message data frames. Every malformed or unsupported message is answered with a status
// error naming the problem, and the connection goes on.
//
// What the application adds (before start()): handlers for client channels (clientPublish), for
// parameters, and services (addService). They run on the I/O thread and must return quickly (hand
// the work over to newest-value slots or queues); a service answers through its reply callback,
// from any thread, whenever it is done. Each connection has a ClientContext: its id and the token
// of its upgrade URL (`?token=...`), so the application can tell the pilot from the observers.
// Incoming messages are rate-limited per connection (a token bucket): beyond it, messages are
// dropped and the client told so (at most one status a second).
//
// Queues: per client at most max_queued_frames outgoing frames; a new message on a channel
// replaces one of the same channel still waiting (newest wins: a state, a frame), unless the
// channel was added with every_message (events: each one counts); when the queue is full the
// oldest data frame of a newest-wins channel is dropped (else the oldest data frame), so a client
// that never reads costs a bounded amount of memory and never delays another. One I/O thread;
// publish() and stop() may be called from any thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/onboard/api/foxglove_protocol.hpp"

namespace gpa::api {

struct ApiServerConfig {
  std::string bind = "127.0.0.1";
  unsigned short port = 8080;  // 0: any free port (see ApiServer::port())
  std::filesystem::path web_root;
  std::string name = "gpa-server";
  ProtocolLimits limits;
  std::size_t max_queued_frames = 64;  // per client
  // Origins a browser page may connect from besides the server's own (Foxglove's web app).
  std::vector<std::string> allowed_origins = {"https://app.foxglove.dev",
                                              "https://studio.foxglove.dev"};
  double max_messages_per_s = 400.0;  // incoming frames per connection, sustained
  double message_burst = 800.0;       // ... and in one burst
};

struct ClientContext {
  std::uint64_t id = 0;  // unique among this server's connections
  std::string token;     // the upgrade URL's ?token= value (percent-decoded), "" without one
};

// What a handler may answer a client with (sent as a status message); no message: all is well.
struct HandlerStatus {
  StatusLevel level = StatusLevel::kError;
  std::string message;
};

struct ApiHandlers {
  // A message on one of the client's advertised channels (clientPublish).
  std::function<std::optional<HandlerStatus>(const ClientContext&, const ClientChannel&,
                                             std::string_view payload)>
      client_message;
  // A client channel advertised (return an error to refuse it).
  std::function<std::optional<HandlerStatus>(const ClientContext&, const ClientChannel&)>
      client_advertise;
  // The connection closed (after its last message).
  std::function<void(const ClientContext&)> client_closed;
  // The current values of the named parameters (all when names is empty); unknown names are left
  // out (the server tells the client which).
  std::function<std::vector<Parameter>(const std::vector<std::string>& names)> get_parameters;
  // Sets one parameter: "" when done, else why not.
  std::function<std::string(const ClientContext&, const Parameter&)> set_parameter;
};

// A service's answer: ok with the response payload (JSON), or the reason it failed. Callable once,
// from any thread, also after the client went away (then it is dropped).
using ServiceReply = std::function<void(bool ok, std::string payload_or_error)>;
using ServiceHandler =
    std::function<void(const ClientContext&, std::string_view request, ServiceReply reply)>;

// An HTTP route of the application (GET and HEAD): the query's parameters, percent-decoded, in;
// the response out. Runs on the I/O thread: it must be quick.
struct HttpRouteResponse {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::vector<std::pair<std::string, std::string>>
      headers;  // e.g. {"Content-Disposition", "attachment; ..."}
  std::string body;
  // A file to send as the body instead (a recording: not read into memory); status 200 only.
  std::filesystem::path file = {};
};
using HttpQuery = std::map<std::string, std::string>;  // a name given twice: the first value
using HttpRouteHandler = std::function<HttpRouteResponse(const HttpQuery& query)>;

struct ApiServerStats {
  std::size_t clients = 0;  // WebSocket connections open now
  std::size_t frames_dropped =
      0;                         // outgoing data frames dropped (replaced or over the queue bound)
  std::size_t errors_sent = 0;   // status errors answered to bad messages
  std::size_t rate_limited = 0;  // incoming messages dropped by the rate limit
};

class ApiServer {
 public:
  explicit ApiServer(ApiServerConfig config);
  ~ApiServer();
  ApiServer(const ApiServer&) = delete;
  ApiServer& operator=(const ApiServer&) = delete;

  // A server channel, advertised to every client that connects after start(). Before start() only.
  // Latched: the newest message is kept and sent at once to every new subscriber (a status that
  // changes seldom). every_message: a message waiting in a client's queue is never replaced by a
  // newer one of the channel (events, one record per replan).
  std::uint32_t addChannel(const std::string& topic, const std::string& encoding,
                           const std::string& schema_name, const std::string& schema,
                           bool latched = false, bool every_message = false);
  // An HTTP route for GET and HEAD of `path` (exactly, with any query). Before start() only.
  void addHttpRoute(const std::string& path, HttpRouteHandler handler);
  // Handlers of client channels and parameters (before start() only).
  void setHandlers(ApiHandlers handlers);
  // A service (JSON request and response), advertised on connect. Before start() only.
  std::uint32_t addService(const std::string& name, const std::string& type,
                           const std::string& request_schema, const std::string& response_schema,
                           ServiceHandler handler);
  // Binds and listens (throws std::runtime_error naming the address and the reason), then serves
  // on its own thread.
  void start();
  unsigned short port() const;  // the bound port (after start)
  const std::string& sessionId() const;
  // Connections subscribed to a channel now (any thread; lets a producer skip unwatched work).
  std::size_t subscriberCount(std::uint32_t channel_id) const;
  // Sends one message of a channel to its subscribers (any thread; each subscriber's
  // queue gets its own frame of it).
  void publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload);
  ApiServerStats stats() const;
  // Closes the listener and every connection and joins the I/O thread (idempotent).
  void stop();

  struct Impl;  // (opaque: shared_state.hpp defines it for the Beast seams)

 private:
  std::shared_ptr<Impl> impl_;  // shared: service replies may outlive the server
};

}  // namespace gpa::api
