// Beast 1.74 (Debian's): the HTTP session reads one request at a time and hands a WebSocket
// upgrade to a WebSocket session with the same socket; both live as shared_ptrs held by their
// pending operations, as in the Boost examples. Everything runs on one io_context thread, so the
// sessions' state needs no locks; publish() and stop() post onto that thread.
#include "server/api/api_server.hpp"

#include <algorithm>
#include <atomic>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/version.hpp>
#include <boost/beast/websocket.hpp>
#include <cctype>
#include <chrono>
#include <deque>
#include <future>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>
#include <variant>

#include "server/api/static_files.hpp"

namespace gpa::api {
namespace {

namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
namespace net = boost::asio;
using tcp = net::ip::tcp;

constexpr std::size_t kHardFrameLimit = 16 * 1024 * 1024;  // beyond this Beast closes (1009)

std::string randomSessionId() {
  std::random_device rd;
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  char buf[64];
  std::snprintf(
      buf, sizeof buf, "%lld-%08x",
      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(now).count()),
      rd());
  return buf;
}

// Whether the subprotocol list of an upgrade request offers ours.
bool offersSubprotocol(beast::string_view header) {
  std::size_t start = 0;
  while (start <= header.size()) {
    std::size_t end = header.find(',', start);
    if (end == beast::string_view::npos) end = header.size();
    beast::string_view token = header.substr(start, end - start);
    while (!token.empty() && token.front() == ' ') token.remove_prefix(1);
    while (!token.empty() && token.back() == ' ') token.remove_suffix(1);
    if (token == kSubprotocol) return true;
    start = end + 1;
  }
  return false;
}

// A query component, percent-decoded ('+' is a space).
std::string percentDecode(beast::string_view raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); ++i) {
    auto hex = [](char c) { return std::isxdigit(static_cast<unsigned char>(c)) != 0; };
    if (raw[i] == '%' && i + 2 < raw.size() && hex(raw[i + 1]) && hex(raw[i + 2])) {
      out.push_back(static_cast<char>(std::stoi(std::string(raw.substr(i + 1, 2)), nullptr, 16)));
      i += 2;
    } else {
      out.push_back(raw[i] == '+' ? ' ' : raw[i]);
    }
  }
  return out;
}

// The value of `key` in the query of a request target ("/path?a=1&token=x"), percent-decoded.
std::string queryValue(beast::string_view target, beast::string_view key) {
  const std::size_t q = target.find('?');
  if (q == beast::string_view::npos) return {};
  beast::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const beast::string_view pair = rest.substr(0, amp);
    rest = amp == beast::string_view::npos ? beast::string_view() : rest.substr(amp + 1);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) != key || eq == beast::string_view::npos) continue;
    return percentDecode(pair.substr(eq + 1));
  }
  return {};
}

// Every parameter of a request target's query, percent-decoded (the first value of a name).
HttpQuery parseQuery(beast::string_view target) {
  HttpQuery out;
  const std::size_t q = target.find('?');
  if (q == beast::string_view::npos) return out;
  beast::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const beast::string_view pair = rest.substr(0, amp);
    rest = amp == beast::string_view::npos ? beast::string_view() : rest.substr(amp + 1);
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    out.emplace(percentDecode(pair.substr(0, eq)), eq == beast::string_view::npos
                                                       ? std::string()
                                                       : percentDecode(pair.substr(eq + 1)));
  }
  return out;
}

}  // namespace

class WsSession;

struct ApiServer::Impl {
  ApiServerConfig config;
  std::string session_id = randomSessionId();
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
  std::set<std::uint32_t> latched;  // channel ids
  std::map<std::uint32_t, std::pair<std::uint64_t, std::string>>
      latched_last;  // newest message (I/O thread)
  std::uint64_t next_client_id = 1;
  std::unique_ptr<std::atomic<long>[]> subscribers;  // per channel id (sized at start)
  std::weak_ptr<Impl> self;                          // for the sessions' service replies
  std::set<std::shared_ptr<WsSession>> sessions;
  std::atomic<bool> started{false}, stopped{false};
  unsigned short bound_port = 0;
  // counters, read from any thread
  std::atomic<std::size_t> clients{0}, frames_dropped{0}, errors_sent{0}, rate_limited{0};

  explicit Impl(ApiServerConfig c) : config(std::move(c)) {}
  void accept();
  bool originAllowed(const http::request<http::string_body>& req) const;
  const Channel* channel(std::uint32_t id) const {
    for (const Channel& c : channels) {
      if (c.id == id) return &c;
    }
    return nullptr;
  }
  const ServiceEntry* service(std::uint32_t id) const {
    for (const ServiceEntry& s : services) {
      if (s.description.id == id) return &s;
    }
    return nullptr;
  }
  ServerInfo info() const {
    ServerInfo i;
    i.name = config.name;
    i.session_id = session_id;
    if (handlers.client_message) i.capabilities.push_back("clientPublish");
    if (!services.empty()) i.capabilities.push_back("services");
    if (handlers.get_parameters) i.capabilities.push_back("parameters");
    if (handlers.client_message || !services.empty()) i.supported_encodings.push_back("json");
    return i;
  }
};

// ---- WebSocket
// ------------------------------------------------------------------------------------

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(tcp::socket&& socket, ApiServer::Impl& server,
            std::weak_ptr<ApiServer::Impl> server_ref)
      : ws_(std::move(socket)),
        server_(server),
        server_ref_(std::move(server_ref)),
        tokens_(server.config.message_burst),
        last_refill_(std::chrono::steady_clock::now()) {}

  void run(http::request<http::string_body> req) {
    context_.id = server_.next_client_id++;
    context_.token = queryValue(req.target(), "token");
    ws_.set_option(websocket::stream_base::timeout::suggested(beast::role_type::server));
    ws_.set_option(websocket::stream_base::decorator([](websocket::response_type& res) {
      res.set(http::field::server, "gpa-server");
      res.set(http::field::sec_websocket_protocol, kSubprotocol);
    }));
    ws_.read_message_max(kHardFrameLimit);
    ws_.async_accept(req, beast::bind_front_handler(&WsSession::onAccept, shared_from_this()));
  }

  void close() {
    if (closing_) return;
    closing_ = true;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

  // A data frame of `channel` (newest wins within the channel; bounded queue).
  void enqueueData(std::uint32_t channel, std::string frame) {
    if (closing_) return;
    for (std::size_t i = writing_ ? 1 : 0; i < queue_.size(); ++i) {
      if (queue_[i].data && queue_[i].channel == channel) {
        queue_[i].bytes = std::move(frame);
        ++server_.frames_dropped;
        return;
      }
    }
    if (queue_.size() >= server_.config.max_queued_frames) {
      for (std::size_t i = writing_ ? 1 : 0; i < queue_.size(); ++i) {
        if (queue_[i].data) {
          queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(i));
          ++server_.frames_dropped;
          break;
        }
      }
      if (queue_.size() >= server_.config.max_queued_frames) {  // all control: drop the new one
        ++server_.frames_dropped;
        return;
      }
    }
    queue_.push_back({std::move(frame), true, true, channel});
    write();
  }

  void publish(std::uint32_t channel, std::uint64_t ts, const std::string& payload) {
    const auto it = sub_of_channel_.find(channel);
    if (it == sub_of_channel_.end()) return;
    enqueueData(channel, messageDataFrame(it->second, ts, payload));
  }

 private:
  struct Frame {
    std::string bytes;
    bool binary = false;
    bool data = false;  // a channel's message data (may be replaced or dropped)
    std::uint32_t channel = 0;
  };

  void onAccept(beast::error_code ec) {
    if (ec) return finish();
    ++server_.clients;
    counted_ = true;
    sendText(serverInfoMessage(server_.info()));
    sendText(advertiseMessage(server_.channels));
    if (!server_.services.empty()) {
      std::vector<Service> services;
      for (const auto& s : server_.services) services.push_back(s.description);
      sendText(advertiseServicesMessage(services));
    }
    read();
  }

  void read() {
    buffer_.clear();
    ws_.async_read(buffer_, beast::bind_front_handler(&WsSession::onRead, shared_from_this()));
  }

  void onRead(beast::error_code ec, std::size_t) {
    if (ec) return finish();
    const std::string frame = beast::buffers_to_string(buffer_.data());
    if (!takeToken()) return read();
    if (ws_.got_text()) {
      handle(parseTextFrame(frame, server_.config.limits));
    } else {
      handle(parseBinaryFrame(frame, server_.config.limits));
    }
    read();
  }

  void error(const std::string& message) {
    ++server_.errors_sent;
    sendText(statusMessage(StatusLevel::kError, message));
  }
  void status(const HandlerStatus& s) {
    if (s.level == StatusLevel::kError) ++server_.errors_sent;
    sendText(statusMessage(s.level, s.message));
  }

  // The rate limit: a token bucket refilled at max_messages_per_s up to message_burst. A message
  // without a token is dropped, and the client hears of it at most once a second.
  bool takeToken() {
    const auto now = std::chrono::steady_clock::now();
    const double rate = server_.config.max_messages_per_s;
    tokens_ = std::min(server_.config.message_burst,
                       tokens_ + rate * std::chrono::duration<double>(now - last_refill_).count());
    last_refill_ = now;
    if (tokens_ >= 1.0) {
      tokens_ -= 1.0;
      return true;
    }
    ++server_.rate_limited;
    ++dropped_since_notice_;
    if (now - last_rate_notice_ >= std::chrono::seconds(1)) {
      last_rate_notice_ = now;
      error("rate limit: more than " + std::to_string(static_cast<long>(rate)) +
            " messages a second; " + std::to_string(dropped_since_notice_) + " dropped");
      dropped_since_notice_ = 0;
    }
    return false;
  }

  void handle(const Parsed& parsed) {
    if (!parsed.message) return error(parsed.error);
    std::visit([this](const auto& m) { on(m); }, *parsed.message);
  }

  void on(const SubscribeOp& op) {
    for (std::size_t i = 0; i < op.subscriptions.size(); ++i) {
      const Subscription& s = op.subscriptions[i];
      const std::string at = "subscribe: subscriptions[" + std::to_string(i) + "]";
      if (server_.channel(s.channel_id) == nullptr) {
        error(at + ".channelId: no channel " + std::to_string(s.channel_id));
      } else if (subs_.count(s.id) != 0) {
        error(at + ".id: subscription " + std::to_string(s.id) + " is already in use");
      } else if (sub_of_channel_.count(s.channel_id) != 0) {
        error(at + ".channelId: channel " + std::to_string(s.channel_id) +
              " is already subscribed (subscription " +
              std::to_string(sub_of_channel_[s.channel_id]) + ")");
      } else {
        subs_[s.id] = s.channel_id;
        sub_of_channel_[s.channel_id] = s.id;
        ++server_.subscribers[s.channel_id];
        if (const auto last = server_.latched_last.find(s.channel_id);
            last != server_.latched_last.end()) {
          enqueueData(s.channel_id,
                      messageDataFrame(s.id, last->second.first, last->second.second));
        }
      }
    }
  }
  void on(const UnsubscribeOp& op) {
    for (std::size_t i = 0; i < op.subscription_ids.size(); ++i) {
      const auto it = subs_.find(op.subscription_ids[i]);
      if (it == subs_.end()) {
        error("unsubscribe: subscriptionIds[" + std::to_string(i) + "]: no subscription " +
              std::to_string(op.subscription_ids[i]));
        continue;
      }
      sub_of_channel_.erase(it->second);
      --server_.subscribers[it->second];
      subs_.erase(it);
    }
  }
  void on(const ClientAdvertiseOp& op) {
    if (!server_.handlers.client_message)
      return error("advertise: this server does not offer clientPublish");
    for (std::size_t i = 0; i < op.channels.size(); ++i) {
      const ClientChannel& c = op.channels[i];
      const std::string at = "advertise: channels[" + std::to_string(i) + "]";
      if (client_channels_.count(c.id) != 0) {
        error(at + ".id: client channel " + std::to_string(c.id) + " is already advertised");
      } else if (c.encoding != "json") {
        error(at + ".encoding: \"" + c.encoding + "\" is not supported (only json)");
      } else if (client_channels_.size() >= server_.config.limits.max_items) {
        error(at + ": more than " + std::to_string(server_.config.limits.max_items) +
              " client channels");
      } else {
        if (server_.handlers.client_advertise) {
          if (const auto refusal = server_.handlers.client_advertise(context_, c)) {
            status(*refusal);
            if (refusal->level == StatusLevel::kError) continue;
          }
        }
        client_channels_[c.id] = c;
      }
    }
  }
  void on(const ClientUnadvertiseOp& op) {
    if (!server_.handlers.client_message)
      return error("unadvertise: this server does not offer clientPublish");
    for (std::size_t i = 0; i < op.channel_ids.size(); ++i) {
      if (client_channels_.erase(op.channel_ids[i]) == 0) {
        error("unadvertise: channelIds[" + std::to_string(i) + "]: client channel " +
              std::to_string(op.channel_ids[i]) + " is not advertised");
      }
    }
  }
  void on(const ClientMessageData& m) {
    if (!server_.handlers.client_message)
      return error("client message data: this server does not offer clientPublish");
    const auto it = client_channels_.find(m.channel_id);
    if (it == client_channels_.end()) {
      return error("client message data: channel " + std::to_string(m.channel_id) +
                   " is not advertised by this client");
    }
    if (const auto answer = server_.handlers.client_message(context_, it->second, m.payload))
      status(*answer);
  }
  void on(const GetParametersOp& op) {
    if (!server_.handlers.get_parameters)
      return error("getParameters: this server does not offer parameters");
    const std::vector<Parameter> values = server_.handlers.get_parameters(op.names);
    for (const std::string& name : op.names) {
      const bool known = std::any_of(values.begin(), values.end(),
                                     [&](const Parameter& p) { return p.name == name; });
      if (!known) error("getParameters: parameterNames: no parameter \"" + name + "\"");
    }
    sendText(parameterValuesMessage(values, op.id));
  }
  void on(const SetParametersOp& op) {
    if (!server_.handlers.get_parameters || !server_.handlers.set_parameter) {
      return error("setParameters: this server does not offer parameters");
    }
    std::vector<std::string> names;
    for (std::size_t i = 0; i < op.parameters.size(); ++i) {
      const Parameter& p = op.parameters[i];
      if (const std::string e = server_.handlers.set_parameter(context_, p); !e.empty()) {
        error("setParameters: parameters[" + std::to_string(i) + "] (" + p.name + "): " + e);
      }
      names.push_back(p.name);
    }
    if (op.id) sendText(parameterValuesMessage(server_.handlers.get_parameters(names), op.id));
  }
  void on(const ServiceCallRequest& call) {
    const auto* service = server_.service(call.service_id);
    if (service == nullptr) {
      ++server_.errors_sent;
      return sendText(serviceCallFailureMessage(
          call.service_id, call.call_id,
          "service call request: no service " + std::to_string(call.service_id)));
    }
    if (call.encoding != "json") {
      ++server_.errors_sent;
      return sendText(serviceCallFailureMessage(call.service_id, call.call_id,
                                                service->description.name + ": encoding \"" +
                                                    call.encoding +
                                                    "\" is not supported (only json)"));
    }
    // The reply comes back onto the I/O thread, to this connection if it is still open.
    auto reply = [weak_server = server_ref_, weak_self = weak_from_this(),
                  service_id = call.service_id, call_id = call.call_id,
                  name = service->description.name](bool ok, std::string payload) {
      const auto server = weak_server.lock();
      if (!server) return;
      net::post(
          server->ioc, [weak_self, service_id, call_id, name, ok, payload = std::move(payload)] {
            const auto self = weak_self.lock();
            if (!self) return;
            if (ok) {
              self->sendBinary(serviceCallResponseFrame(service_id, call_id, "json", payload));
            } else {
              ++self->server_.errors_sent;
              self->sendText(serviceCallFailureMessage(service_id, call_id, name + ": " + payload));
            }
          });
    };
    service->handler(context_, call.payload, std::move(reply));
  }

  void sendBinary(std::string bytes) {
    if (closing_) return;
    queue_.push_back({std::move(bytes), true, false, 0});
    write();
  }

  void sendText(std::string text) {
    if (closing_) return;
    queue_.push_back({std::move(text), false, false, 0});
    write();
  }

  void write() {
    if (writing_ || queue_.empty() || closing_) return;
    writing_ = true;
    ws_.binary(queue_.front().binary);
    ws_.async_write(net::buffer(queue_.front().bytes),
                    beast::bind_front_handler(&WsSession::onWrite, shared_from_this()));
  }

  void onWrite(beast::error_code ec, std::size_t) {
    writing_ = false;
    if (ec) return finish();
    queue_.pop_front();
    write();
  }

  void finish() {
    closing_ = true;
    if (counted_) {
      counted_ = false;
      --server_.clients;
      if (server_.handlers.client_closed) server_.handlers.client_closed(context_);
    }
    for (const auto& [channel, sub] : sub_of_channel_) --server_.subscribers[channel];
    sub_of_channel_.clear();
    subs_.clear();
    server_.sessions.erase(shared_from_this());
  }

  websocket::stream<beast::tcp_stream> ws_;
  ApiServer::Impl& server_;
  std::weak_ptr<ApiServer::Impl> server_ref_;
  ClientContext context_;
  std::map<std::uint32_t, ClientChannel> client_channels_;
  double tokens_;
  std::chrono::steady_clock::time_point last_refill_, last_rate_notice_{};
  std::size_t dropped_since_notice_ = 0;
  beast::flat_buffer buffer_;
  std::deque<Frame> queue_;
  bool writing_ = false, closing_ = false, counted_ = false;
  std::map<std::uint32_t, std::uint32_t> subs_;            // subscription id -> channel id
  std::map<std::uint32_t, std::uint32_t> sub_of_channel_;  // channel id -> subscription id
};

// ---- HTTP
// -----------------------------------------------------------------------------------------

class HttpSession : public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(tcp::socket&& socket, ApiServer::Impl& server,
              std::weak_ptr<ApiServer::Impl> server_ref)
      : stream_(std::move(socket)), server_(server), server_ref_(std::move(server_ref)) {}

  void run() { read(); }

 private:
  void read() {
    parser_.emplace();
    parser_->body_limit(64 * 1024);
    stream_.expires_after(std::chrono::seconds(30));
    http::async_read(stream_, buffer_, *parser_,
                     beast::bind_front_handler(&HttpSession::onRead, shared_from_this()));
  }

  void onRead(beast::error_code ec, std::size_t) {
    if (ec) return close();
    http::request<http::string_body> req = parser_->release();
    if (websocket::is_upgrade(req)) {
      if (!offersSubprotocol(req[http::field::sec_websocket_protocol])) {
        return reply(plain(req, http::status::bad_request,
                           "WebSocket upgrade without the subprotocol foxglove.websocket.v1\n"));
      }
      if (!server_.originAllowed(req))
        return reply(plain(req, http::status::forbidden, "Origin not allowed\n"));
      stream_.expires_never();
      auto ws = std::make_shared<WsSession>(stream_.release_socket(), server_, server_ref_);
      server_.sessions.insert(ws);
      ws->run(std::move(req));
      return;
    }
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      auto res = plain(req, http::status::method_not_allowed, "only GET and HEAD\n");
      res.set(http::field::allow, "GET, HEAD");
      return reply(std::move(res));
    }
    const std::string target(req.target());
    if (target == "/healthz" || target.rfind("/healthz?", 0) == 0) {
      auto res = plain(req, http::status::ok,
                       "{\"status\":\"ok\",\"sessionId\":\"" + server_.session_id + "\"}\n");
      res.set(http::field::content_type, "application/json");
      return reply(std::move(res));
    }
    const std::string path = target.substr(0, target.find('?'));
    if (const auto route = server_.routes.find(path); route != server_.routes.end()) {
      HttpRouteResponse out;
      try {
        out = route->second(parseQuery(req.target()));
      } catch (const std::exception& e) {
        out = HttpRouteResponse{500,
                                "text/plain; charset=utf-8",
                                {},
                                std::string("internal error: ") + e.what() + "\n"};
      }
      http::response<http::string_body> res{static_cast<http::status>(out.status), req.version()};
      res.set(http::field::server, "gpa-server");
      res.set(http::field::content_type, out.content_type);
      res.set(http::field::cache_control, "no-cache");
      for (const auto& [name, value] : out.headers) res.set(name, value);
      res.keep_alive(req.keep_alive());
      res.body() = std::move(out.body);
      res.prepare_payload();
      if (req.method() == http::verb::head) res.body().clear();  // (the length stays the GET's)
      return reply(std::move(res));
    }
    const StaticFile file = resolveStaticFile(server_.config.web_root, target);
    if (!file.error.empty())
      return reply(plain(req, static_cast<http::status>(file.status), file.error + "\n"));
    http::file_body::value_type body;
    body.open(file.path.c_str(), beast::file_mode::scan, ec);
    if (ec) return reply(plain(req, http::status::not_found, "cannot open " + target + "\n"));
    const auto size = body.size();
    if (req.method() == http::verb::head) {
      http::response<http::empty_body> res{http::status::ok, req.version()};
      res.set(http::field::server, "gpa-server");
      res.set(http::field::content_type, std::string(mimeType(file.path)));
      res.content_length(size);
      res.keep_alive(req.keep_alive());
      return reply(std::move(res));
    }
    http::response<http::file_body> res{std::piecewise_construct, std::make_tuple(std::move(body)),
                                        std::make_tuple(http::status::ok, req.version())};
    res.set(http::field::server, "gpa-server");
    res.set(http::field::content_type, std::string(mimeType(file.path)));
    res.set(http::field::cache_control, "no-cache");
    res.content_length(size);
    res.keep_alive(req.keep_alive());
    reply(std::move(res));
  }

  static http::response<http::string_body> plain(const http::request<http::string_body>& req,
                                                 http::status status, std::string body) {
    http::response<http::string_body> res{status, req.version()};
    res.set(http::field::server, "gpa-server");
    res.set(http::field::content_type, "text/plain; charset=utf-8");
    res.keep_alive(req.keep_alive());
    res.body() = req.method() == http::verb::head ? std::string() : std::move(body);
    res.prepare_payload();
    return res;
  }

  template <typename Body>
  void reply(http::response<Body>&& res) {
    auto sp = std::make_shared<http::response<Body>>(std::move(res));
    const bool close_after = sp->need_eof();
    http::async_write(
        stream_, *sp,
        [self = shared_from_this(), sp, close_after](beast::error_code ec, std::size_t) {
          if (ec || close_after) return self->close();
          self->read();
        });
  }

  void close() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
  }

  beast::tcp_stream stream_;
  ApiServer::Impl& server_;
  std::weak_ptr<ApiServer::Impl> server_ref_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::string_body>> parser_;
};

// ---- The server
// ------------------------------------------------------------------------------------

bool ApiServer::Impl::originAllowed(const http::request<http::string_body>& req) const {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return true;  // not a browser page (a native client, a test)
  const std::string o(origin->value());
  const std::string host(req[http::field::host]);
  if (o == "http://" + host || o == "https://" + host) return true;
  return std::find(config.allowed_origins.begin(), config.allowed_origins.end(), o) !=
         config.allowed_origins.end();
}

void ApiServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (!acceptor.is_open()) return;  // stopped
    } else {
      std::make_shared<HttpSession>(std::move(socket), *this, self)->run();
    }
    accept();
  });
}

ApiServer::ApiServer(ApiServerConfig config) : impl_(std::make_shared<Impl>(std::move(config))) {
  impl_->self = impl_;
}

void ApiServer::setHandlers(ApiHandlers handlers) {
  if (impl_->started) throw std::logic_error("ApiServer::setHandlers after start()");
  impl_->handlers = std::move(handlers);
}

std::uint32_t ApiServer::addService(const std::string& name, const std::string& type,
                                    const std::string& request_schema,
                                    const std::string& response_schema, ServiceHandler handler) {
  if (impl_->started) throw std::logic_error("ApiServer::addService after start()");
  const auto id = static_cast<std::uint32_t>(impl_->services.size() + 1);
  impl_->services.push_back(
      {{id, name, type, request_schema, response_schema}, std::move(handler)});
  return id;
}

ApiServer::~ApiServer() { stop(); }

std::uint32_t ApiServer::addChannel(const std::string& topic, const std::string& encoding,
                                    const std::string& schema_name, const std::string& schema,
                                    bool latched) {
  if (impl_->started) throw std::logic_error("ApiServer::addChannel after start()");
  const auto id = static_cast<std::uint32_t>(impl_->channels.size() + 1);
  impl_->channels.push_back({id, topic, encoding, schema_name, schema});
  if (latched) impl_->latched.insert(id);
  return id;
}

void ApiServer::addHttpRoute(const std::string& path, HttpRouteHandler handler) {
  if (impl_->started) throw std::logic_error("ApiServer::addHttpRoute after start()");
  if (path.empty() || path.front() != '/')
    throw std::invalid_argument("ApiServer::addHttpRoute: a path begins with /");
  impl_->routes[path] = std::move(handler);
}

void ApiServer::start() {
  if (impl_->started.exchange(true)) throw std::logic_error("ApiServer::start called twice");
  beast::error_code ec;
  const auto address = net::ip::make_address(impl_->config.bind, ec);
  if (ec)
    throw std::runtime_error("bad --bind address \"" + impl_->config.bind + "\": " + ec.message());
  const tcp::endpoint endpoint(address, impl_->config.port);
  auto& a = impl_->acceptor;
  a.open(endpoint.protocol(), ec);
  if (!ec) a.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(endpoint, ec);
  if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + impl_->config.bind + ":" +
                             std::to_string(impl_->config.port) + ": " + ec.message());
  }
  impl_->bound_port = a.local_endpoint().port();
  impl_->subscribers = std::make_unique<std::atomic<long>[]>(impl_->channels.size() + 1);
  impl_->accept();
  impl_->thread = std::thread([this] { impl_->ioc.run(); });
}

unsigned short ApiServer::port() const { return impl_->bound_port; }

std::size_t ApiServer::subscriberCount(std::uint32_t channel_id) const {
  if (!impl_->subscribers || channel_id == 0 || channel_id > impl_->channels.size()) return 0;
  return static_cast<std::size_t>(std::max(0L, impl_->subscribers[channel_id].load()));
}
const std::string& ApiServer::sessionId() const { return impl_->session_id; }

void ApiServer::publish(std::uint32_t channel_id, std::uint64_t timestamp_ns, std::string payload) {
  if (!impl_->started || impl_->stopped) return;  // nobody to send it to (and nothing would run it)
  net::post(impl_->ioc,
            [impl = impl_.get(), channel_id, timestamp_ns, payload = std::move(payload)] {
              for (const auto& s : impl->sessions) s->publish(channel_id, timestamp_ns, payload);
              if (impl->latched.count(channel_id) != 0)
                impl->latched_last[channel_id] = {timestamp_ns, payload};
            });
}

ApiServerStats ApiServer::stats() const {
  ApiServerStats s;
  s.clients = impl_->clients;
  s.frames_dropped = impl_->frames_dropped;
  s.errors_sent = impl_->errors_sent;
  s.rate_limited = impl_->rate_limited;
  return s;
}

void ApiServer::stop() {
  if (!impl_->started || impl_->stopped.exchange(true)) return;
  if (!impl_->thread.joinable()) {  // start() failed: nothing runs
    beast::error_code ec;
    impl_->acceptor.close(ec);
    return;
  }
  // Close the listener and every WebSocket on the I/O thread, give the closes a moment to be
  // sent, then stop the loop (idle HTTP keep-alive sessions die with it).
  std::promise<void> closed;
  net::post(impl_->ioc, [impl = impl_.get(), &closed] {
    beast::error_code ec;
    impl->acceptor.close(ec);
    const auto sessions = impl->sessions;  // close() may erase from the set
    for (const auto& s : sessions) s->close();
    closed.set_value();
  });
  closed.get_future().wait_for(std::chrono::seconds(2));
  impl_->ioc.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->sessions.clear();
}

}  // namespace gpa::api
