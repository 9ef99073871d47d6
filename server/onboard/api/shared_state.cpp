#include "server/onboard/api/shared_state.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <random>

namespace gpa::api {

ApiServer::Impl::Impl(ApiServerConfig c) : config(std::move(c)), session_id(randomSessionId()) {}

bool ApiServer::Impl::originAllowed(const http::request<http::string_body>& req) const {
  const auto origin = req.find(http::field::origin);
  if (origin == req.end()) return true;  // not a browser page (a native client, a test)
  const std::string o(origin->value());
  const std::string host(req[http::field::host]);
  if (o == "http://" + host || o == "https://" + host) return true;
  return std::find(config.allowed_origins.begin(), config.allowed_origins.end(), o) !=
         config.allowed_origins.end();
}

const Channel* ApiServer::Impl::channel(std::uint32_t id) const {
  for (const Channel& c : channels) {
    if (c.id == id) return &c;
  }
  return nullptr;
}

const ApiServer::Impl::ServiceEntry* ApiServer::Impl::service(std::uint32_t id) const {
  for (const ServiceEntry& s : services) {
    if (s.description.id == id) return &s;
  }
  return nullptr;
}

ServerInfo ApiServer::Impl::info() const {
  ServerInfo i;
  i.name = config.name;
  i.session_id = session_id;
  if (handlers.client_message) i.capabilities.push_back("clientPublish");
  if (!services.empty()) i.capabilities.push_back("services");
  if (handlers.get_parameters) i.capabilities.push_back("parameters");
  if (handlers.client_message || !services.empty()) i.supported_encodings.push_back("json");
  return i;
}

void ApiServer::Impl::publishNow(std::uint32_t channel_id, std::uint64_t timestamp_ns,
                                 const std::string& payload) {
  for (const auto& s : sessions) publishTo(*s, channel_id, timestamp_ns, payload);
  if (latched.count(channel_id) != 0) latched_last[channel_id] = {timestamp_ns, payload};
}

void ApiServer::Impl::closeAll() {
  const auto open = sessions;  // a close may erase from the set
  for (const auto& s : open) closeSession(*s);
}

// ---- Helpers ----------------------------------------------------------------------------------

namespace {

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

}  // namespace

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

}  // namespace gpa::api
