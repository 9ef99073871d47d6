// The flight controller's commands (hardware/mavlink, MavlinkVehicle): arm, disarm, offboard (PX4)
// or guided (ArduPilot), hold and land, each an empty JSON request answered with the flight
// controller's COMMAND_ACK ("arm: accepted"; a refusal is the call's failure, which the API
// prefixes with the service's name: "arm: denied (MAV_RESULT 2)", "arm: no COMMAND_ACK in 3
// attempts"). The pilot's calls only, and only with a
// flight controller as the vehicle: the server never arms or takes control by itself.
#include <nlohmann/json.hpp>

#include "hardware/mavlink/mavlink_vehicle.hpp"
#include "server/onboard/app/app_impl.hpp"

namespace gpa::app {

using json = nlohmann::json;

void GpaApp::Impl::addVehicleServices(const AddService& service) {
  using mavlink::MavlinkVehicle;
  using Command = mavlink::CommandOutcome (MavlinkVehicle::*)();
  // wants: the autopilot the service is for (offboard: PX4, guided: ArduPilot), else kUnknown.
  auto command = [this](const char* name, Command run, mavlink::Autopilot wants) {
    return [this, name, run, wants](const api::ClientContext& client, const json&,
                                    api::ServiceReply& reply) {
      const std::shared_ptr<MavlinkVehicle>& fc = session->config().flight_controller;
      if (!fc)
        return reply(false,
                     "no flight controller: the vehicle is the simulator (gpa-server --vehicle "
                     "mavlink:...)");
      const PilotRole::Holder h = pilot.holder();
      if (!h.pilot || *h.pilot != client.id)
        return reply(false, "only the pilot commands the flight controller");
      const mavlink::Autopilot autopilot = fc->status().autopilot;
      if (wants != mavlink::Autopilot::kUnknown && autopilot != mavlink::Autopilot::kUnknown &&
          autopilot != wants) {
        return reply(false,
                     std::string("the flight controller is ") + mavlink::toString(autopilot) +
                         ": use " +
                         (autopilot == mavlink::Autopilot::kArduPilot ? "guided" : "offboard"));
      }
      const mavlink::CommandOutcome outcome = ((*fc).*run)();
      session->event("vehicle", "the pilot asked: " + outcome.message);
      // A failure's message gets the service's name from the API ("arm: denied ...").
      const std::string prefix = std::string(name) + ": ";
      if (!outcome.accepted)
        return reply(false, outcome.message.starts_with(prefix)
                                ? outcome.message.substr(prefix.size())
                                : outcome.message);
      reply(true, okReply(outcome.message, {{"result", outcome.result}}));
    };
  };
  using mavlink::Autopilot;
  service("arm", kEmptySchema, command("arm", &MavlinkVehicle::arm, Autopilot::kUnknown));
  service("disarm", kEmptySchema, command("disarm", &MavlinkVehicle::disarm, Autopilot::kUnknown));
  service("offboard", kEmptySchema, command("offboard", &MavlinkVehicle::engage, Autopilot::kPx4));
  service("guided", kEmptySchema,
          command("guided", &MavlinkVehicle::engage, Autopilot::kArduPilot));
  service("hold", kEmptySchema, command("hold", &MavlinkVehicle::hold, Autopilot::kUnknown));
  service("land", kEmptySchema, command("land", &MavlinkVehicle::land, Autopilot::kUnknown));
}

}  // namespace gpa::app
