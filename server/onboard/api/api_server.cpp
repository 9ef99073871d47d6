// ApiServer's public face over the Beast seams of shared_state.hpp: configuration before start(),
// then the I/O thread; publish() and stop() post onto it.
#include "server/onboard/api/api_server.hpp"

#include <algorithm>
#include <boost/asio/post.hpp>
#include <chrono>
#include <future>
#include <stdexcept>
#include <thread>

#include "server/onboard/api/shared_state.hpp"

namespace gpa::api {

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
                                    bool latched, bool every_message) {
  if (impl_->started) throw std::logic_error("ApiServer::addChannel after start()");
  const auto id = static_cast<std::uint32_t>(impl_->channels.size() + 1);
  impl_->channels.push_back({id, topic, encoding, schema_name, schema});
  if (latched) impl_->latched.insert(id);
  if (every_message) impl_->every_message.insert(id);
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
  impl_->listen();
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
              impl->publishNow(channel_id, timestamp_ns, payload);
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
    impl->closeAll();
    closed.set_value();
  });
  closed.get_future().wait_for(std::chrono::seconds(2));
  impl_->ioc.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->sessions.clear();
}

}  // namespace gpa::api
