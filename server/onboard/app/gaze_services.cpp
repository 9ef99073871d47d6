// The eye tracker's validation services (GazeValidation): gaze_validation_begin gives the targets
// and starts recording, gaze_validation_target {index} tells that a target now shows on the
// console's FPV panel, gaze_validation_end computes the accuracy and precision in degrees of the
// FPV camera's field of view and keeps them for the status service; gaze_calibration_start and
// gaze_calibration_stop start and stop Pupil Capture's own calibration through Pupil Remote. The
// pilot's calls only, and only with an eye tracker as the gaze source (the mouse points where it
// looks).
#include <chrono>
#include <future>
#include <nlohmann/json.hpp>

#include "hardware/json/field_reader.hpp"
#include "server/onboard/app/app_impl.hpp"

namespace gpa::app {

using json = nlohmann::json;

json numberOrNull(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json validationJson(const GazeValidation::Result& r) {
  json targets = json::array();
  for (const GazeValidation::TargetResult& t : r.targets)
    targets.push_back({{"u", t.target.u},
                       {"v", t.target.v},
                       {"samples", t.samples},
                       {"error_deg", numberOrNull(t.error_deg)}});
  return {{"accuracy_deg", numberOrNull(r.accuracy_deg)},
          {"precision_deg", numberOrNull(r.precision_deg)},
          {"samples", r.samples},
          {"targets", std::move(targets)}};
}

void GpaApp::Impl::addGazeServices(const AddService& service) {
  // "" when this connection may validate, else why not.
  auto refused = [this](const api::ClientContext& client) -> std::string {
    if (!validation) return "no eye tracker is the gaze source (gpa-server --gaze pupil:...)";
    const PilotRole::Holder h = pilot.holder();
    if (!h.pilot || *h.pilot != client.id) return "only the pilot validates the gaze";
    return {};
  };
  // Pupil Capture's calibration: its answer, or why there is none (waits at most 2 s).
  auto calibration = [this, refused](bool start) {
    return [this, refused, start](const api::ClientContext& client, const json&,
                                  api::ServiceReply& reply) {
      if (std::string e = refused(client); !e.empty()) return reply(false, e);
      std::future<std::string> answer = start ? eye->startCalibration() : eye->stopCalibration();
      if (answer.wait_for(std::chrono::seconds(2)) != std::future_status::ready)
        return reply(false, "Pupil Capture did not answer within 2 s");
      std::string said;
      try {
        said = answer.get();
      } catch (const std::exception& e) {
        return reply(false, e.what());
      }
      const std::string line = std::string("Pupil Capture's calibration ") +
                               (start ? "started" : "stopped") + " (it answered \"" + said + "\")";
      session->event("gaze", line);
      reply(true, okReply(line, {{"answer", said}}));
    };
  };
  service("gaze_calibration_start", kEmptySchema, calibration(true));
  service("gaze_calibration_stop", kEmptySchema, calibration(false));
  service("gaze_validation_begin", kEmptySchema,
          [this, refused](const api::ClientContext& client, const json&, api::ServiceReply& reply) {
            if (std::string e = refused(client); !e.empty()) return reply(false, e);
            validation->begin();
            json targets = json::array();
            for (const GazeValidation::Target& t : GazeValidation::nineTargets())
              targets.push_back({{"u", t.u}, {"v", t.v}});
            session->event("gaze", "validation begun: 9 targets");
            reply(true, okReply("look at each target as it shows",
                                {{"targets", std::move(targets)},
                                 {"settle_s", validation->config().settle_s},
                                 {"dwell_s", validation->config().dwell_s}}));
          });
  service(
      "gaze_validation_target",
      R"({"type":"object","properties":{"index":{"type":"integer"}},"required":["index"]})",
      [this, refused](const api::ClientContext& client, const json& j, api::ServiceReply& reply) {
        if (std::string e = refused(client); !e.empty()) return reply(false, e);
        const fields::Field request(j);
        request.allowOnly({"index"});
        const int index = request["index"].integer(0, 8);
        if (std::string e = validation->show(index, pupil::steadyNow()); !e.empty())
          return reply(false, e);
        reply(true, okReply("target " + std::to_string(index)));
      });
  service("gaze_validation_end", kEmptySchema,
          [this, refused](const api::ClientContext& client, const json&, api::ServiceReply& reply) {
            if (std::string e = refused(client); !e.empty()) return reply(false, e);
            const std::optional<GazeValidation::Result> r = validation->finish(pupil::steadyNow());
            if (!r) return reply(false, "no validation has begun (gaze_validation_begin)");
            const std::uint64_t at = wallNowNs();
            {
              std::lock_guard lock(validation_mutex);
              last_validation = r;
              last_validation_ns = at;
            }
            json out = validationJson(*r);
            out["at_ns"] = at;
            char line[160];
            if (r->accuracy_deg)
              std::snprintf(line, sizeof line,
                            "validation: accuracy %.2f deg, precision %.2f deg over %d samples",
                            *r->accuracy_deg, r->precision_deg.value_or(0.0), r->samples);
            else
              std::snprintf(line, sizeof line, "validation: no target was looked at (%d samples)",
                            r->samples);
            session->event("gaze", line);
            reply(true, okReply(line, out));
          });
}

}  // namespace gpa::app
