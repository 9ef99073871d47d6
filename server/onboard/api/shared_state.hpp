// The API server's state shared by its Beast seams (private to server/onboard/api), after the
// Boost 1.74 example websocket/server/chat-multi: the listener (listener.cpp: binds, listens,
// accepts), the HTTP session (http_session.cpp: one request at a time; a WebSocket upgrade is
// handed over with the same socket), the WebSocket session (websocket_session.cpp: the
// foxglove.websocket.v1 connection, its subscriptions and its bounded queue), and this state
// (shared_state.cpp: the channels, services, handlers and the open WebSocket sessions). Sessions
// live as shared_ptrs held by their pending operations. Everything runs on the one io_context
// thread, so the state needs no locks; ApiServer::publish() and stop() post onto that thread.
//
// Beast's WebSocket headers stay in websocket_session.cpp: the other seams reach a WebSocket
// session through the functions declared here.
#pragma once

#include <atomic>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core/string.hpp>
#include <boost/beast/http/message.hpp>
#include <boost/beast/http/string_body.hpp>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/onboard/api/api_server.hpp"

namespace gpa::api {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;

class WebSocketSession;

struct ApiServer::Impl {
  ApiServerConfig config;
  std::string session_id;
  net::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  std::thread thread;
  std::vector<Channel> channels;
  ApiHandlers handlers;
  struct ServiceEntry {
    Service description;
    ServiceHandler handler;
  };
  std::vector<ServiceEntry> services;
  std::map<std::string, HttpRouteHandler> routes;
  std::set<std::uint32_t> latched;        // channel ids
  std::set<std::uint32_t> every_message;  // channel ids whose messages are never replaced
  std::map<std::uint32_t, std::pair<std::uint64_t, std::string>>
      latched_last;  // newest message (I/O thread)
  std::uint64_t next_client_id = 1;
  std::unique_ptr<std::atomic<long>[]> subscribers;  // per channel id (sized at start)
  std::weak_ptr<Impl> self;                          // for the sessions' service replies
  std::set<std::shared_ptr<WebSocketSession>> sessions;
  std::atomic<bool> started{false}, stopped{false};
  unsigned short bound_port = 0;
  // counters, read from any thread
  std::atomic<std::size_t> clients{0}, frames_dropped{0}, errors_sent{0}, rate_limited{0};

  explicit Impl(ApiServerConfig c);

  // ---- listener.cpp ----
  // Opens, binds and listens on config.bind:config.port (throws std::runtime_error naming the
  // address and the reason); sets bound_port.
  void listen();
  // Accepts connections, each into an HTTP session, until the acceptor closes.
  void accept();

  // ---- shared_state.cpp ----
  // Whether an upgrade's Origin may connect: none (not a browser page), the server's own host, or
  // one of config.allowed_origins.
  bool originAllowed(const http::request<http::string_body>& req) const;
  const Channel* channel(std::uint32_t id) const;
  const ServiceEntry* service(std::uint32_t id) const;
  ServerInfo info() const;
  // One message of a channel to every WebSocket session (its subscribers send it), kept if the
  // channel is latched. I/O thread.
  void publishNow(std::uint32_t channel_id, std::uint64_t timestamp_ns, const std::string& payload);
  // Closes every WebSocket session. I/O thread.
  void closeAll();
};

// ---- HTTP and WebSocket helpers (shared_state.cpp) ----

std::string randomSessionId();
// Whether the subprotocol list of an upgrade request offers ours.
bool offersSubprotocol(beast::string_view header);
// The value of `key` in the query of a request target ("/path?a=1&token=x"), percent-decoded.
std::string queryValue(beast::string_view target, beast::string_view key);
// Every parameter of a request target's query, percent-decoded (the first value of a name).
HttpQuery parseQuery(beast::string_view target);

// ---- The seams ----

// An HTTP session on an accepted socket (http_session.cpp).
void runHttpSession(tcp::socket&& socket, ApiServer::Impl& server,
                    std::weak_ptr<ApiServer::Impl> server_ref);
// A WebSocket session taking over an HTTP session's socket with its upgrade request, added to
// server.sessions (websocket_session.cpp).
void runWebSocketSession(tcp::socket&& socket, http::request<http::string_body>&& upgrade,
                         ApiServer::Impl& server, std::weak_ptr<ApiServer::Impl> server_ref);
// A channel's message to one session (sent if it subscribes to the channel), and its close.
void publishTo(WebSocketSession& session, std::uint32_t channel_id, std::uint64_t timestamp_ns,
               const std::string& payload);
void closeSession(WebSocketSession& session);

}  // namespace gpa::api
