#include "hardware/pupil/pupil_client.hpp"

#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "hardware/pupil/clock_offset.hpp"
#include "hardware/pupil/pupil_messages.hpp"

namespace gpa::pupil {
namespace {

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// "v" of "name=v" among '&'-separated pairs; throws on an unknown or malformed pair.
std::string surfaceOf(std::string_view query, std::string_view spec) {
  std::string surface;
  while (!query.empty()) {
    const std::size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    query = amp == std::string_view::npos ? std::string_view() : query.substr(amp + 1);
    const std::size_t eq = pair.find('=');
    const std::string_view key = pair.substr(0, eq);
    if (key != "surface" || eq == std::string_view::npos)
      throw std::invalid_argument("--gaze " + std::string(spec) + ": unknown option \"" +
                                  std::string(pair) + "\" (surface=NAME)");
    surface = std::string(pair.substr(eq + 1));
    if (surface.empty() || surface.size() > 64 ||
        surface.find_first_of(" \t\r\n") != std::string::npos)
      throw std::invalid_argument("--gaze " + std::string(spec) +
                                  ": surface: expected a name of 1..64 characters without spaces");
  }
  return surface;
}

// A TCP port, 1..65535, as the whole text; none otherwise.
std::optional<int> portNumber(std::string_view text) {
  int p = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), p);
  if (ec != std::errc() || end != text.data() + text.size() || p < 1 || p > 65535)
    return std::nullopt;
  return p;
}

}  // namespace

double steadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string PupilEndpoint::remote() const {
  const bool v6 = host.find(':') != std::string::npos;
  return "tcp://" + (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

std::string PupilEndpoint::subscription() const {
  return surface.empty() ? "gaze." : "surfaces." + surface;
}

std::string PupilEndpoint::spec() const {
  return "pupil:" + remote() + (surface.empty() ? "" : "?surface=" + surface);
}

PupilEndpoint parsePupilEndpoint(std::string_view spec) {
  const std::string all(spec);
  auto fail = [&](const std::string& why) {
    throw std::invalid_argument("--gaze " + all + ": " + why);
  };
  constexpr std::string_view kScheme = "pupil:tcp://";
  if (!spec.starts_with(kScheme)) fail("expected pupil:tcp://HOST[:PORT][?surface=NAME]");
  std::string_view rest = spec.substr(kScheme.size());
  PupilEndpoint e;
  if (const std::size_t q = rest.find('?'); q != std::string_view::npos) {
    e.surface = surfaceOf(rest.substr(q + 1), spec);
    rest = rest.substr(0, q);
  }
  std::string_view port;
  if (rest.starts_with('[')) {  // [IPv6]:port
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) fail("unclosed [ in the host");
    e.host = std::string(rest.substr(1, close - 1));
    rest = rest.substr(close + 1);
    if (rest.starts_with(':'))
      port = rest.substr(1);
    else if (!rest.empty())
      fail("expected :PORT after the host");
  } else {
    const std::size_t colon = rest.rfind(':');
    e.host = std::string(rest.substr(0, colon));
    if (colon != std::string_view::npos) port = rest.substr(colon + 1);
  }
  if (e.host.empty()) fail("no host");
  if (e.host.find_first_of("/ ") != std::string::npos) fail("\"" + e.host + "\" is not a host");
  if (!port.empty() || rest.ends_with(':')) {
    const std::optional<int> p = portNumber(port);
    if (!p) fail("port: expected 1..65535, got \"" + std::string(port) + "\"");
    e.port = *p;
  }
  return e;
}

std::string validate(const PupilClientConfig& c) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (c.endpoint.host.empty()) return "endpoint: no host";
  if (!positive(c.request_timeout_s)) return "request_timeout_s: must be positive";
  if (!positive(c.reconnect_s)) return "reconnect_s: must be positive";
  if (c.clock_rounds < 1) return "clock_rounds: must be at least 1";
  if (!positive(c.clock_refresh_s)) return "clock_refresh_s: must be positive";
  if (!positive(c.stall_s)) return "stall_s: must be positive";
  if (!positive(c.report_interval_s)) return "report_interval_s: must be positive";
  return {};
}

struct PupilClient::Impl {
  PupilClientConfig config;
  SampleHandler on_samples;
  EventHandler on_event;

  mutable std::mutex mutex;  // status, stopping, commands
  std::condition_variable wake;
  PupilStatus status;
  bool stopping = false;
  struct Command {
    std::string text;
    std::promise<std::string> answer;
  };
  std::deque<Command> commands;  // for Pupil Remote, queued while connected

  std::future<std::string> queue(const std::string& text) {
    Command c{text, {}};
    std::future<std::string> answer = c.answer.get_future();
    std::lock_guard lock(mutex);
    if (!status.connected) {
      c.answer.set_exception(std::make_exception_ptr(
          std::runtime_error("Pupil Capture is not connected (" + config.endpoint.remote() + ")")));
    } else {
      commands.push_back(std::move(c));
    }
    return answer;
  }
  // Every command still queued fails with `why` (the connection ended).
  void failCommands(const std::string& why) {
    std::deque<Command> left;
    {
      std::lock_guard lock(mutex);
      left.swap(commands);
    }
    for (Command& c : left)
      c.answer.set_exception(std::make_exception_ptr(std::runtime_error(why)));
  }
  // Sends the queued commands; false when one went unanswered (the socket is then unusable).
  bool sendCommands(zmq::socket_t& req) {
    for (;;) {
      Command c;
      {
        std::lock_guard lock(mutex);
        if (commands.empty()) return true;
        c = std::move(commands.front());
        commands.pop_front();
      }
      const std::optional<std::string> reply = request(req, c.text);
      if (!reply) {
        c.answer.set_exception(std::make_exception_ptr(
            std::runtime_error("Pupil Remote did not answer `" + c.text + "` within " +
                               fixed(config.request_timeout_s, 1) + " s")));
        return false;
      }
      c.answer.set_value(reply->substr(0, 200));
    }
  }
  std::thread thread;

  zmq::context_t context{1};
  ClockOffset clock;

  // Sleeps up to s seconds; false when stopping.
  bool pause(double s) {
    std::unique_lock lock(mutex);
    return !wake.wait_for(lock, std::chrono::duration<double>(s), [&] { return stopping; });
  }
  bool stopRequested() const {
    std::lock_guard lock(mutex);
    return stopping;
  }
  void setError(const std::string& e) {
    std::lock_guard lock(mutex);
    status.last_error = e;
  }
  void tell(const std::string& line) {
    if (on_event) on_event("pupil: " + line);
  }

  zmq::socket_t remoteSocket() {
    zmq::socket_t s(context, zmq::socket_type::req);
    const int ms = static_cast<int>(std::lround(config.request_timeout_s * 1000.0));
    s.set(zmq::sockopt::linger, 0);
    s.set(zmq::sockopt::rcvtimeo, ms);
    s.set(zmq::sockopt::sndtimeo, ms);
    s.connect(config.endpoint.remote());
    return s;
  }

  // One request to Pupil Remote; none when unanswered in time (the socket is then unusable).
  std::optional<std::string> request(zmq::socket_t& s, const std::string& command) {
    if (!s.send(zmq::buffer(command), zmq::send_flags::none)) return std::nullopt;
    zmq::message_t reply;
    if (!s.recv(reply, zmq::recv_flags::none)) return std::nullopt;
    return reply.to_string();
  }

  // One clock round; false when unanswered or not a time.
  bool clockRound(zmq::socket_t& s) {
    ClockRound r;
    r.sent = steadyNow();
    const std::optional<std::string> t = request(s, "t");
    r.received = steadyNow();
    if (!t) return false;
    try {
      std::size_t used = 0;
      r.device = std::stod(*t, &used);
      if (used != t->size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      setError("Pupil Remote answered `t` with \"" + t->substr(0, 40) + "\", not a time");
      return false;
    }
    if (!clock.add(r)) return false;
    std::lock_guard lock(mutex);
    status.offset_s = clock.offset();
    status.round_trip_s = clock.roundTrip();
    return true;
  }

  void markLost(const std::string& why, bool& told) {
    {
      std::lock_guard lock(mutex);
      status.connected = false;
      status.last_error = why;
    }
    failCommands(why);
    if (!told) tell(why + ": gaze lost; retrying every " + fixed(config.reconnect_s, 1) + " s");
    told = true;
  }

  void run() {
    bool told_lost = false;
    while (!stopRequested()) {
      try {
        session(told_lost);
      } catch (const zmq::error_t& e) {
        markLost("ZeroMQ: " + std::string(e.what()), told_lost);
      }
      if (!pause(config.reconnect_s)) return;
    }
  }

  // One connection, until the device is lost or stop(). Throws zmq::error_t.
  void session(bool& told_lost) {
    const std::string remote = config.endpoint.remote();
    zmq::socket_t req = remoteSocket();
    const std::optional<std::string> version = request(req, "v");
    if (!version) return markLost("Pupil Remote at " + remote + " does not answer", told_lost);
    const std::optional<std::string> sub_port = request(req, "SUB_PORT");
    const int port = sub_port ? portNumber(*sub_port).value_or(0) : 0;
    if (port == 0)
      return markLost("Pupil Remote at " + remote + " gave no SUB_PORT" +
                          (sub_port ? " (\"" + sub_port->substr(0, 40) + "\")" : ""),
                      told_lost);
    clock.clear();
    for (int i = 0; i < config.clock_rounds; ++i)
      if (!clockRound(req))
        return markLost("Pupil Remote at " + remote + " did not tell its time", told_lost);

    PupilEndpoint data = config.endpoint;
    data.port = port;
    zmq::socket_t sub(context, zmq::socket_type::sub);
    sub.set(zmq::sockopt::linger, 0);
    sub.set(zmq::sockopt::rcvhwm, 1000);
    const std::string subscription = config.endpoint.subscription();
    sub.set(zmq::sockopt::subscribe, subscription);
    sub.connect(data.remote());
    {
      std::lock_guard lock(mutex);
      status.connected = true;
      status.version = version->substr(0, 64);
      status.sub_port = port;
      ++status.connections;
    }
    told_lost = false;
    tell("connected to Pupil Capture " + version->substr(0, 64) + " at " + remote + ", " +
         (config.endpoint.surface.empty() ? "gaze of the world camera"
                                          : "gaze on surface \"" + config.endpoint.surface + "\"") +
         " from port " + std::to_string(port) + "; clock offset " + fixed(*clock.offset(), 6) +
         " s (round trip " + fixed(*clock.roundTrip() * 1e3, 2) + " ms)");

    double last_round = steadyNow(), last_gaze = steadyNow(), last_report = 0.0;
    bool stalled = false;
    long dropped_since_report = 0;
    std::string last_fault;
    std::vector<zmq::message_t> parts;
    std::vector<PupilSample> samples;
    while (!stopRequested()) {
      zmq::pollitem_t item{sub.handle(), 0, ZMQ_POLLIN, 0};
      zmq::poll(&item, 1, std::chrono::milliseconds(50));
      const double now = steadyNow();
      for (int n = 0; n < 1000 && (item.revents & ZMQ_POLLIN); ++n) {
        parts.clear();
        if (!zmq::recv_multipart(sub, std::back_inserter(parts), zmq::recv_flags::dontwait)) break;
        samples.clear();
        long off = 0;
        try {
          if (parts.size() < 2)
            throw MessageError("a message of " + std::to_string(parts.size()) +
                               " frame(s): expected the topic and a payload");
          const std::string topic = parts[0].to_string();
          // ZeroMQ subscribes by prefix: another surface whose name begins alike
          // (surfaces.fpv2) is not ours, and not bad input either.
          if (!config.endpoint.surface.empty() && topic != subscription) continue;
          const auto* bytes = static_cast<const std::uint8_t*>(parts[1].data());
          for (const PupilGaze& g :
               decodeGaze(topic, std::span(bytes, parts[1].size()), subscription)) {
            if (!g.on_surface) {
              ++off;
              continue;
            }
            PupilSample s;
            surfaceToImage(g, s.u, s.v);
            if (s.u < 0.0 || s.u > 1.0 || s.v < 0.0 || s.v > 1.0) {  // on_surf, at the border
              ++off;
              continue;
            }
            s.confidence = g.confidence;
            s.capture_s = clock.toLocal(g.timestamp);
            samples.push_back(s);
          }
        } catch (const MessageError& e) {
          ++dropped_since_report;
          last_fault = e.what();
          std::lock_guard lock(mutex);
          ++status.bad_messages;
          status.last_error = last_fault;
          continue;
        }
        {
          std::lock_guard lock(mutex);
          status.samples += static_cast<long>(samples.size());
          status.off_surface += off;
        }
        if (!samples.empty()) {
          last_gaze = now;
          if (stalled) tell("gaze flows again");
          stalled = false;
          if (on_samples) on_samples(samples);
        }
      }
      if (dropped_since_report > 0 && now - last_report >= config.report_interval_s) {
        tell(std::to_string(dropped_since_report) + " bad message" +
             (dropped_since_report == 1 ? "" : "s") + " dropped (the last: " + last_fault + ")");
        dropped_since_report = 0;
        last_report = now;
      }
      if (!stalled && now - last_gaze > config.stall_s) {
        stalled = true;
        tell("no gaze for " + fixed(config.stall_s, 1) +
             " s (the stream stalled, or the surface is out of the world camera's view)");
      }
      if (!sendCommands(req))
        return markLost("Pupil Remote at " + remote + " stopped answering", told_lost);
      if (now - last_round >= config.clock_refresh_s) {
        last_round = now;
        if (!clockRound(req))
          return markLost("Pupil Remote at " + remote + " stopped answering", told_lost);
      }
    }
  }
};

PupilClient::PupilClient(PupilClientConfig config, SampleHandler on_samples, EventHandler on_event)
    : impl_(std::make_unique<Impl>()) {
  if (const std::string e = validate(config); !e.empty())
    throw std::invalid_argument("pupil client: " + e);
  impl_->config = std::move(config);
  impl_->on_samples = std::move(on_samples);
  impl_->on_event = std::move(on_event);
}

PupilClient::~PupilClient() { stop(); }

void PupilClient::start() {
  if (impl_->thread.joinable()) return;
  impl_->thread = std::thread([this] { impl_->run(); });
}

void PupilClient::stop() {
  {
    std::lock_guard lock(impl_->mutex);
    impl_->stopping = true;
  }
  impl_->wake.notify_all();
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->failCommands("the Pupil Core client stopped");
}

PupilStatus PupilClient::status() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->status;
}

const PupilClientConfig& PupilClient::config() const { return impl_->config; }

std::future<std::string> PupilClient::startCalibration() { return impl_->queue("C"); }
std::future<std::string> PupilClient::stopCalibration() { return impl_->queue("c"); }

}  // namespace gpa::pupil
