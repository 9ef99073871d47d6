// A deadline on the flight's clock, for waits on what a running session publishes at a rate of its
// flight. The session flies in real time while the machine keeps up and falls behind the wall
// when it does not (a sanitised build beside other work: it lets the lag go, see
// session::Session), so "a /scene within 2 s" is 2 s of the flight, not of the wall.
//
// expired() once the clock has moved on by `flight_s` since the deadline was made (a reset's new
// flight counts from its 0), or has stood still for `stall` of the wall: a session that stopped
// ticking fails the wait in bounded time, as does one that ticks and never publishes.
#pragma once

#include <chrono>
#include <functional>
#include <utility>

namespace gpa::test {

class FlightDeadline {
 public:
  FlightDeadline(std::function<double()> clock, double flight_s,
                 std::chrono::milliseconds stall = std::chrono::seconds(10))
      : clock_(std::move(clock)),
        flight_s_(flight_s),
        stall_(stall),
        last_(clock_()),
        last_change_(std::chrono::steady_clock::now()) {}

  bool expired() {
    const double now = clock_();
    const auto wall = std::chrono::steady_clock::now();
    if (now != last_) {
      advanced_ += now > last_ ? now - last_ : now;  // (a new flight starts at 0)
      last_ = now;
      last_change_ = wall;
    }
    return advanced_ >= flight_s_ || wall - last_change_ > stall_;
  }

  double advanced() const { return advanced_; }  // flight seconds since the deadline was made

 private:
  std::function<double()> clock_;
  double flight_s_;
  std::chrono::milliseconds stall_;
  double last_;
  double advanced_ = 0.0;
  std::chrono::steady_clock::time_point last_change_;
};

}  // namespace gpa::test
