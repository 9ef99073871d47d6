// A client of Pupil Capture's (or Pupil Service's) network API (hardware/README.md, Pupil Core):
// Pupil Remote (a ZeroMQ REQ socket, port 50020 by default) is asked for the version, the data
// socket's port (SUB_PORT) and, in timed rounds, Pupil time (`t`, ClockOffset); the data socket
// (SUB) is subscribed to the gaze on one surface (`surfaces.<name>`) or, for a head-fixed setup,
// to `gaze.`. Every gaze datum is handed over with its capture time on our clock
// (std::chrono::steady_clock, s), converted from Pupil time by the measured offset, and its look
// on the FPV image (the surface is the FPV panel: pupil_messages.hpp, surfaceToImage).
//
// The device may vanish at any time: a clock round unanswered within request_timeout_s means it
// is gone, the sockets are closed and a new connection is tried every reconnect_s, by itself,
// until stop(). Gaze that stops arriving (no datum for stall_s) is told once. A message that is
// not well-formed gaze is dropped and counted; the drops are told at most once a report_interval_s
// with the last one's fault. The consumer's watchdog, not this client, decides that gaze is lost
// (no fresh sample). Commands for Pupil Capture (its calibration) wait for the thread and go out
// between clock rounds. One thread; ZeroMQ's headers stay in the .cpp.
#pragma once

#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace gpa::pupil {

struct PupilEndpoint {
  std::string host;                  // as given: a name or an address
  int port = 50020;                  // Pupil Remote's
  std::string surface;               // "": head-fixed, the world camera's gaze (topic gaze.)
  std::string remote() const;        // "tcp://host:port"
  std::string subscription() const;  // "surfaces.<surface>" or "gaze."
  std::string spec() const;          // as parsePupilEndpoint reads it
};
// "pupil:tcp://HOST[:PORT][?surface=NAME]"; throws std::invalid_argument naming the fault.
PupilEndpoint parsePupilEndpoint(std::string_view spec);

struct PupilClientConfig {
  PupilEndpoint endpoint;
  double request_timeout_s = 0.5;  // Pupil Remote's answer; longer: the device is gone
  double reconnect_s = 1.0;        // between connection attempts while it is gone
  int clock_rounds = 10;           // rounds of `t` at connection
  double clock_refresh_s = 1.0;    // then one round this often (the liveness check too)
  double stall_s = 1.0;            // no gaze datum this long: "stalled" (told once)
  double report_interval_s = 1.0;  // dropped messages are told at most this often
};
std::string validate(const PupilClientConfig& config);  // "" or what is wrong

struct PupilSample {
  double u = 0.0, v = 0.0;  // the FPV image, normalised (0..1, origin top-left)
  double confidence = 0.0;  // 0..1
  double capture_s = 0.0;   // capture time on our clock (steadyNow's)
};

struct PupilStatus {
  bool connected = false;
  std::string version;             // Pupil Capture's, as `v` answers
  int sub_port = 0;                // the data socket's port
  std::optional<double> offset_s;  // Pupil time - our time
  std::optional<double> round_trip_s;
  long samples = 0;       // gaze data handed over
  long bad_messages = 0;  // dropped: malformed, missing fields, out of range, wrong topic
  long off_surface = 0;   // gaze data that fell outside the surface (not handed over)
  long connections = 0;   // successful connections so far
  std::string last_error;
};

// Our clock: std::chrono::steady_clock in seconds.
double steadyNow();

class PupilClient {
 public:
  // Called on the client's thread: a message's gaze on the surface, oldest first; and one line
  // for a person (connection, loss, stall, dropped messages).
  using SampleHandler = std::function<void(const std::vector<PupilSample>&)>;
  using EventHandler = std::function<void(const std::string&)>;

  // Throws std::invalid_argument on a bad config. Nothing is opened before start().
  PupilClient(PupilClientConfig config, SampleHandler on_samples, EventHandler on_event);
  ~PupilClient();  // stop()
  PupilClient(const PupilClient&) = delete;
  PupilClient& operator=(const PupilClient&) = delete;

  void start();
  void stop();  // idempotent; returns within about request_timeout_s
  PupilStatus status() const;
  // Pupil Capture's own calibration (its selected method, e.g. the screen marker calibration),
  // started and stopped through Pupil Remote (`C`, `c`): the future holds Capture's answer, or a
  // std::runtime_error when it is not connected or does not answer within request_timeout_s.
  std::future<std::string> startCalibration();
  std::future<std::string> stopCalibration();
  const PupilClientConfig& config() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace gpa::pupil
