// The simulator's gaze operator (hardware/sim/operators) flying a gpa-server over the network, on
// a thread of its own, for the live tests: it sees the drone only through /vehicle/state and
// speaks only the protocol (gaze and throttle on the client channels, with the pilot's token), as
// a person at the console with an eye tracker would; it counts the course events it hears.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "hardware/sim/operators.hpp"
#include "hardware/sim/scenario.hpp"
#include "server/offline/eval/trial.hpp"
#include "tests/common/foxglove_client.hpp"

namespace gpa::test {

// What the test pilot sees of the drone: the newest /vehicle/state.
class MirrorVehicle final : public link::Vehicle {
 public:
  link::VehicleState state() const override { return state_; }
  void command(const link::TrajectorySetpoint&) override {}
  void set(const nlohmann::json& s) {
    state_.t = s["t"].get<double>();
    auto vec = [](const nlohmann::json& j) {
      return Eigen::Vector3d(j["x"].get<double>(), j["y"].get<double>(), j["z"].get<double>());
    };
    state_.position = vec(s["p"]);
    state_.velocity = vec(s["v"]);
    const nlohmann::json& q = s["q"];
    state_.attitude = Eigen::Quaterniond(q["w"].get<double>(), q["x"].get<double>(),
                                         q["y"].get<double>(), q["z"].get<double>());
  }

 private:
  link::VehicleState state_;
};

// The simulated gaze operator flying through the protocol, on a thread of its own.
class NetworkPilot {
 public:
  NetworkPilot(unsigned short port, const sim::Scenario& scenario, const std::string& token)
      : scenario_(scenario), client_(port, "/?token=" + token) {
    gaze_ = client_.advertise("/operator/gaze", "gpa.GazeInput");
    throttle_ = client_.advertise("/operator/throttle", "gpa.ThrottleInput");
    client_.subscribe("/vehicle/state");
    client_.subscribe("/session/events");
    client_.subscribe("/session/metrics");
    thread_ = std::thread([this] {
      try {
        fly();
      } catch (const std::exception& e) {  // a failure named in the test, not std::terminate
        ++errors_;
        ADD_FAILURE() << "the pilot's connection failed while flying: " << e.what();
      }
    });
  }
  ~NetworkPilot() {
    quit_ = true;
    thread_.join();
  }
  int passed() const { return passed_; }
  int missed() const { return missed_; }
  int collisions() const { return collisions_; }
  int replans() const { return replans_; }  // from /session/metrics
  int errors() const { return errors_; }
  double flownTime() const { return t_; }

 private:
  void fly() {
    const geometry::CameraModel fpv = eval::defaultFpvCamera();
    sim::OperatorConfig config;
    config.desired_speed = scenario_.task.desired_speed;
    sim::SimOperator person(scenario_, vehicle_, fpv, sim::OperatorKind::kGaze, 7, config);
    const double w = fpv.intrinsics.width, h = fpv.intrinsics.height;
    while (!quit_) {
      const auto in = client_.next(std::chrono::milliseconds(200));
      if (!in) continue;
      if (in->text) {
        if (in->message.value("op", "") == "status" && in->message.value("level", 0) == 2) {
          ++errors_;
          ADD_FAILURE() << "the pilot got an error: " << in->message.dump();
        }
        continue;
      }
      if (in->topic == "/session/events") {
        const nlohmann::json e = nlohmann::json::parse(in->payload);
        const std::string m = e.value("message", "");
        if (e["kind"] == "course") (m.rfind("passed", 0) == 0 ? passed_ : missed_)++;
        if (e["kind"] == "collision") ++collisions_;
        continue;
      }
      if (in->topic == "/session/metrics") {
        replans_ = nlohmann::json::parse(in->payload)["replans"].get<int>();
        continue;
      }
      if (in->topic != "/vehicle/state") continue;
      vehicle_.set(nlohmann::json::parse(in->payload));
      const double t = vehicle_.state().t;
      t_ = t;
      for (const intent::GazeSample& s : person.gaze().poll(t)) {
        // A tracker reports normalised image coordinates: clamped to the image, as Pupil's are.
        const double u = std::clamp((s.pixel.x() + 0.5) / w, 0.0, 1.0),
                     v = std::clamp((s.pixel.y() + 0.5) / h, 0.0, 1.0);
        client_.publish(gaze_, nlohmann::json{{"u", u},
                                              {"v", v},
                                              {"confidence", s.confidence},
                                              {"t", s.t},
                                              {"source", "test-operator"}}
                                   .dump());
      }
      if (const auto th = person.throttle().poll(t))
        client_.publish(throttle_, nlohmann::json{{"value", th->value}, {"t", th->t}}.dump());
    }
  }

  const sim::Scenario& scenario_;
  FoxgloveClient client_;
  MirrorVehicle vehicle_;
  std::uint32_t gaze_ = 0, throttle_ = 0;
  std::thread thread_;
  std::atomic<bool> quit_{false};
  std::atomic<int> passed_{0}, missed_{0}, collisions_{0}, replans_{0}, errors_{0};
  std::atomic<double> t_{0.0};
};

}  // namespace gpa::test
