#include <algorithm>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <variant>

#include "server/onboard/api/shared_state.hpp"

namespace gpa::api {

namespace websocket = beast::websocket;

namespace {

constexpr std::size_t kHardFrameLimit = 16 * 1024 * 1024;  // beyond this Beast closes (1009)

}  // namespace

class WebSocketSession : public std::enable_shared_from_this<WebSocketSession> {
 public:
  WebSocketSession(tcp::socket&& socket, ApiServer::Impl& server,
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
    ws_.async_accept(req,
                     beast::bind_front_handler(&WebSocketSession::onAccept, shared_from_this()));
  }

  void close() {
    if (closing_) return;
    closing_ = true;
    beast::error_code ec;
    beast::get_lowest_layer(ws_).socket().close(ec);
  }

  // A data frame of `channel` (newest wins within the channel unless it keeps every message;
  // bounded queue).
  void enqueueData(std::uint32_t channel, std::string frame) {
    if (closing_) return;
    const auto every = [this](std::uint32_t c) { return server_.every_message.count(c) != 0; };
    const std::size_t first = writing_ ? 1 : 0;  // the frame being written stays
    if (!every(channel)) {
      for (std::size_t i = first; i < queue_.size(); ++i) {
        if (queue_[i].data && queue_[i].channel == channel) {
          queue_[i].bytes = std::move(frame);
          ++server_.frames_dropped;
          return;
        }
      }
    }
    if (queue_.size() >= server_.config.max_queued_frames) {
      // The oldest data frame of a newest-wins channel goes first, else the oldest data frame.
      std::size_t victim = queue_.size();
      for (std::size_t i = first; i < queue_.size(); ++i) {
        if (!queue_[i].data) continue;
        if (victim == queue_.size()) victim = i;
        if (!every(queue_[i].channel)) {
          victim = i;
          break;
        }
      }
      if (victim < queue_.size()) {
        queue_.erase(queue_.begin() + static_cast<std::ptrdiff_t>(victim));
        ++server_.frames_dropped;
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
    ws_.async_read(buffer_,
                   beast::bind_front_handler(&WebSocketSession::onRead, shared_from_this()));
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
                    beast::bind_front_handler(&WebSocketSession::onWrite, shared_from_this()));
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

void runWebSocketSession(tcp::socket&& socket, http::request<http::string_body>&& upgrade,
                         ApiServer::Impl& server, std::weak_ptr<ApiServer::Impl> server_ref) {
  auto ws = std::make_shared<WebSocketSession>(std::move(socket), server, std::move(server_ref));
  server.sessions.insert(ws);
  ws->run(std::move(upgrade));
}

void publishTo(WebSocketSession& session, std::uint32_t channel_id, std::uint64_t timestamp_ns,
               const std::string& payload) {
  session.publish(channel_id, timestamp_ns, payload);
}

void closeSession(WebSocketSession& session) { session.close(); }

}  // namespace gpa::api
