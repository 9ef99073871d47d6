#include <stdexcept>
#include <string>

#include "server/onboard/api/shared_state.hpp"

namespace gpa::api {

void ApiServer::Impl::listen() {
  beast::error_code ec;
  const auto address = net::ip::make_address(config.bind, ec);
  if (ec) throw std::runtime_error("bad --bind address \"" + config.bind + "\": " + ec.message());
  const tcp::endpoint endpoint(address, config.port);
  auto& a = acceptor;
  a.open(endpoint.protocol(), ec);
  if (!ec) a.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) a.bind(endpoint, ec);
  if (!ec) a.listen(net::socket_base::max_listen_connections, ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + config.bind + ":" + std::to_string(config.port) +
                             ": " + ec.message());
  }
  bound_port = a.local_endpoint().port();
}

void ApiServer::Impl::accept() {
  acceptor.async_accept([this](beast::error_code ec, tcp::socket socket) {
    if (ec) {
      if (!acceptor.is_open()) return;  // stopped
    } else {
      runHttpSession(std::move(socket), *this, self);
    }
    accept();
  });
}

}  // namespace gpa::api
