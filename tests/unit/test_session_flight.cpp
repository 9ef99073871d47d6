// A session's flight options and its end (server/onboard/session): bad options and sticks get
// messages naming the problem; an rc, perception-unaware flight says so on /vehicle/state; a flight
// whose time limit passes ends by itself (run state finished, the clock standing still, a "flight"
// event, the report's end "time limit") with metrics checked against what is known of a drone
// hovering at racing's start (1 m above the floor, 5 m from the first ring, nobody flying it).
// The session runs with realtime = false (as fast as the CPU allows); no timing is asserted.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "hardware/sim/scenario.hpp"
#include "server/onboard/session/session.hpp"

namespace gpa::session {
namespace {

using nlohmann::json;

struct Recorded {
  std::mutex mutex;
  std::vector<json> events;
  json last_state;
};

SessionConfig fastConfig() {
  SessionConfig c;
  c.realtime = false;
  return c;
}

std::unique_ptr<Session> makeSession(Recorded& out) {
  return std::make_unique<Session>(
      fastConfig(), sim::loadScenario("racing"),
      [&out](Topic topic, std::uint64_t, std::string payload) {
        if (topic != Topic::kSessionEvents && topic != Topic::kVehicleState) return;
        std::lock_guard lock(out.mutex);
        (topic == Topic::kSessionEvents ? out.events.emplace_back() : out.last_state) =
            json::parse(payload);
      },
      [](Topic topic) {
        return topic != Topic::kFpvImage && topic != Topic::kFpvAnnotations &&
               topic != Topic::kScene;
      });
}

// Waits (at most a generous bound, so that a broken session fails instead of hanging) for `done`.
template <typename F>
bool waitFor(F done, std::chrono::seconds bound = std::chrono::seconds(120)) {
  const auto until = std::chrono::steady_clock::now() + bound;
  while (!done()) {
    if (std::chrono::steady_clock::now() > until) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

TEST(SessionFlight, BadOptionsAndSticksAreRefusedNamingTheProblem) {
  FlightOptions o;
  EXPECT_EQ(validate(o), "");
  o.time_limit_s = 0.0;
  EXPECT_EQ(validate(o), "time_limit_s: must be a positive number of seconds");
  o.time_limit_s = std::nan("");
  EXPECT_EQ(validate(o), "time_limit_s: must be a positive number of seconds");
  o.time_limit_s = 1e6;
  EXPECT_EQ(validate(o), "time_limit_s: must be at most 86400 s (a day)");
  o.time_limit_s = 30.0;
  EXPECT_EQ(validate(o), "");

  Recorded out;
  auto s = makeSession(out);
  FlightOptions bad;
  bad.time_limit_s = -1.0;
  EXPECT_EQ(s->setFlightOptions(bad), "time_limit_s: must be a positive number of seconds");
  EXPECT_FALSE(s->nextFlightOptions().time_limit_s);  // refused: nothing changed
  EXPECT_EQ(s->pushSticks(1.5, 0.0, 0.0), "roll must lie in -1..1");
  EXPECT_EQ(s->pushSticks(0.0, -1.01, 0.0), "pitch must lie in -1..1");
  EXPECT_EQ(s->pushSticks(0.0, 0.0, std::nan("")), "climb must be a finite number");
  EXPECT_EQ(s->pushSticks(0.0, std::numeric_limits<double>::infinity(), 0.0),
            "pitch must be a finite number");
  EXPECT_EQ(s->pushSticks(-1.0, 1.0, 0.5), "");  // a gaze flight keeps them (and does not use them)
  // The current flight: the defaults, with the scenario's time limit filled in.
  const FlightOptions now = s->flightOptions();
  EXPECT_EQ(now.intent, sim::OperatorKind::kGaze);
  EXPECT_TRUE(now.perception_aware);
  ASSERT_TRUE(now.time_limit_s);
  EXPECT_EQ(*now.time_limit_s, 120.0);  // racing's task
}

TEST(SessionFlight, OptionsApplyFromTheNextResetAndShowOnTheVehicleState) {
  Recorded out;
  auto s = makeSession(out);
  FlightOptions rc;
  rc.intent = sim::OperatorKind::kRc;
  rc.perception_aware = false;
  ASSERT_EQ(s->setFlightOptions(rc), "");
  EXPECT_EQ(s->flightOptions().intent, sim::OperatorKind::kGaze);  // not before the reset
  s->reset();
  EXPECT_EQ(s->flightOptions().intent, sim::OperatorKind::kRc);
  EXPECT_FALSE(s->flightOptions().perception_aware);
  EXPECT_EQ(s->status().flight, 1);
  s->start();
  ASSERT_TRUE(waitFor([&] {
    std::lock_guard lock(out.mutex);
    return out.last_state.value("flight", -1) == 1 && out.last_state.value("t", 0.0) > 0.0;
  }));
  std::lock_guard lock(out.mutex);
  EXPECT_EQ(out.last_state["intent"], "rc");
  EXPECT_EQ(out.last_state["perception_aware"], false);
  EXPECT_EQ(out.last_state["run_state"], "running");
}

TEST(SessionFlight, TheTimeLimitEndsTheFlightByItself) {
  Recorded out;
  auto s = makeSession(out);
  std::mutex m;
  std::vector<FlightReport> ended;
  s->onFlightEnd([&](const FlightReport& r) {
    std::lock_guard lock(m);
    ended.push_back(r);
  });
  FlightOptions o;
  o.time_limit_s = 0.5;
  ASSERT_EQ(s->setFlightOptions(o), "");
  s->reset();
  s->start();
  ASSERT_TRUE(waitFor([&] { return s->status().state == RunState::kFinished; }));
  const SessionStatus st = s->status();
  EXPECT_EQ(st.end, "time limit");
  EXPECT_NEAR(st.t, 0.5, 1e-9);  // the clock stopped at the limit ...
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(s->status().t, st.t);  // ... and stands still
  {
    std::lock_guard lock(m);
    ASSERT_EQ(ended.size(), 1u);  // told once
    EXPECT_EQ(ended[0].end, "time limit");
    EXPECT_EQ(ended[0].flight, 1);
  }
  {
    std::lock_guard lock(out.mutex);
    bool told = false;
    for (const json& e : out.events)
      told = told ||
             (e["kind"] == "flight" && e["message"] == "time limit 0.5 s reached, 0/10 passed");
    EXPECT_TRUE(told) << json(out.events).dump();
    EXPECT_EQ(out.last_state["run_state"], "finished");
  }

  const FlightReport r = s->report();
  EXPECT_EQ(r.scenario, "racing");
  EXPECT_EQ(r.end, "time limit");
  EXPECT_NEAR(r.sim_time_s, 0.5, 1e-9);
  ASSERT_TRUE(r.options.time_limit_s);
  EXPECT_EQ(*r.options.time_limit_s, 0.5);
  EXPECT_GT(r.started_at_ns, 0u);
  // Nobody flew it: the drone hung at the start, (0, 0, 1), 1 m above the floor (the nearest
  // surface: ring1 is 5 m ahead), the drone's radius 0.2 m.
  const eval::TrialMetrics& mt = r.metrics;
  EXPECT_EQ(mt.total, 10);
  EXPECT_EQ(mt.passed, 0);
  EXPECT_EQ(mt.resolved, 0);
  ASSERT_TRUE(mt.success_rate);
  EXPECT_EQ(*mt.success_rate, 0.0);
  EXPECT_FALSE(mt.finish_time_s);
  EXPECT_FALSE(mt.topological_stability);  // no plan, no switch
  EXPECT_EQ(mt.collisions, 0);
  ASSERT_TRUE(mt.min_clearance_m);
  EXPECT_NEAR(*mt.min_clearance_m, 1.0 - 0.2, 0.05);
  EXPECT_FALSE(mt.mean_speed);  // no cruise
  EXPECT_LT(mt.max_speed, 0.3);
  EXPECT_TRUE(mt.first_seen_m.empty());  // racing has no surprise obstacle

  // start() on a finished flight does nothing but say a reset is needed.
  s->start();
  EXPECT_EQ(s->status().state, RunState::kFinished);
  {
    std::lock_guard lock(out.mutex);
    ASSERT_FALSE(out.events.empty());
    EXPECT_EQ(out.events.back()["message"],
              "flight 1 has reached its time limit: reset for a new flight");
  }
  s->reset();
  EXPECT_EQ(s->status().state, RunState::kReady);
  EXPECT_EQ(s->status().end, "");
  EXPECT_EQ(s->report().end, "ready");
}

}  // namespace
}  // namespace gpa::session
