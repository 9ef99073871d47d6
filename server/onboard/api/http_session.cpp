#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket/rfc6455.hpp>
#include <chrono>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

#include "server/onboard/api/shared_state.hpp"
#include "server/onboard/api/static_files.hpp"

namespace gpa::api {
namespace {

namespace websocket = beast::websocket;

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
      runWebSocketSession(stream_.release_socket(), std::move(req), server_, server_ref_);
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
      if (!out.file.empty() && out.status == 200) {
        http::file_body::value_type body;
        body.open(out.file.c_str(), beast::file_mode::scan, ec);
        if (ec) return reply(plain(req, http::status::not_found, "cannot open " + path + "\n"));
        if (req.method() == http::verb::head) {
          http::response<http::empty_body> res{http::status::ok, req.version()};
          res.set(http::field::server, "gpa-server");
          res.set(http::field::content_type, out.content_type);
          for (const auto& [name, value] : out.headers) res.set(name, value);
          res.content_length(body.size());
          res.keep_alive(req.keep_alive());
          return reply(std::move(res));
        }
        http::response<http::file_body> res{std::piecewise_construct,
                                            std::make_tuple(std::move(body)),
                                            std::make_tuple(http::status::ok, req.version())};
        res.set(http::field::server, "gpa-server");
        res.set(http::field::content_type, out.content_type);
        res.set(http::field::cache_control, "no-cache");
        for (const auto& [name, value] : out.headers) res.set(name, value);
        res.content_length(res.body().size());
        res.keep_alive(req.keep_alive());
        return reply(std::move(res));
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

}  // namespace

void runHttpSession(tcp::socket&& socket, ApiServer::Impl& server,
                    std::weak_ptr<ApiServer::Impl> server_ref) {
  std::make_shared<HttpSession>(std::move(socket), server, std::move(server_ref))->run();
}

}  // namespace gpa::api
