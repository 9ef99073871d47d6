// gpa-server's pilot role and the pilot's channels (/operator/gaze, /operator/throttle,
// /operator/sticks).
//
// The connection whose upgrade URL carries ?token=<pilot token> becomes the pilot when it first
// advertises or publishes, if no other connection holds the role; take() hands the role over (the
// take_pilot service, after checking the token), release() gives it up, closing the connection
// frees it. Every other connection is an observer: what it publishes on the operator channels is
// refused with a status error, at most once a second per channel, and the flight goes on.
// With an eye tracker as the gaze source (gpa-server --gaze pupil:...), /operator/gaze is refused
// (the console's mouse is then no gaze), the same way: told at most once a second.
// Thread-safe (one mutex: the role, the refusal notices and the gaze source).
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "server/onboard/api/api_server.hpp"

namespace gpa::session {
class Session;
}

namespace gpa::app {

class PilotRole {
 public:
  // device_gaze: "" when the pilot's /operator/gaze is the gaze, else the eye tracker's name
  // ("pupil"), reported as the gaze source.
  explicit PilotRole(std::string token, std::string device_gaze = {});

  // A message on a client channel: a channel of ours, from the pilot, a JSON object whose fields
  // are in range, handed to the session. nullopt: accepted, or refused and already told this
  // second; else the status error to send.
  std::optional<api::HandlerStatus> onMessage(session::Session& session,
                                              const api::ClientContext& client,
                                              const api::ClientChannel& channel,
                                              std::string_view payload);
  // A client channel advertised: ours, and by the pilot (else a warning: publishing on it will be
  // refused).
  std::optional<api::HandlerStatus> onAdvertise(const api::ClientContext& client,
                                                const api::ClientChannel& channel);

  void take(std::uint64_t client);
  bool release(std::uint64_t client);  // false: the connection is not the pilot
  void closed(std::uint64_t client);   // its notices forgotten; the role freed if it held it

  struct Holder {
    std::optional<std::uint64_t> pilot;
    std::string
        gaze_source;  // the pilot's gaze "source" ("mouse", "pupil", ...), "none" before any
  };
  Holder holder() const;

 private:
  // The role for a connection that publishes or advertises: refused (the status) or granted.
  std::optional<api::HandlerStatus> check(const api::ClientContext& client,
                                          const std::string& topic, bool advertising);
  // Whether this connection was told about this channel within the last second (else it is now);
  // under mutex_.
  bool toldRecently(std::uint64_t client, const std::string& topic);

  const std::string token_;
  const std::string device_gaze_;
  mutable std::mutex mutex_;
  std::optional<std::uint64_t> pilot_;
  std::string gaze_source_ = "none";
  std::map<std::pair<std::uint64_t, std::string>, std::chrono::steady_clock::time_point>
      last_refusal_;
};

}  // namespace gpa::app
