// The experiments' part of GpaApp: the `experiments` service lists the `gpa-eval experiment`
// folders of the experiments directory (experiment_results.hpp) for the console's results page,
// and GET /experiments/file?name=FOLDER&file=F serves one's data.json or SVG plot.
#include <nlohmann/json.hpp>

#include "server/onboard/app/app_impl.hpp"
#include "server/onboard/app/experiment_results.hpp"

namespace gpa::app {

using nlohmann::json;

void GpaApp::Impl::addExperimentServices(const AddService& service) {
  service("experiments", kEmptySchema,
          [this](const api::ClientContext&, const json&, api::ServiceReply& reply) {
            const json list = listExperiments(experiments_dir);
            reply(true, okReply(std::to_string(list.size()) + " experiments in " +
                                    experiments_dir.string(),
                                {{"experiments", list}, {"dir", experiments_dir.string()}}));
          });
  server.addHttpRoute("/experiments/file", [this](const api::HttpQuery& q) {
    api::HttpRouteResponse out;
    const auto name = q.find("name"), file = q.find("file");
    if (q.size() != 2 || name == q.end() || file == q.end()) {
      out.status = 400;
      out.body = "expected ?name=FOLDER&file=F (an experiment the experiments service lists)\n";
      return out;
    }
    const std::optional<std::filesystem::path> path =
        experimentFile(experiments_dir, name->second, file->second);
    if (!path) {
      out.status = 404;
      out.body = "no file \"" + file->second + "\" in an experiment named \"" + name->second +
                 "\" (data.json or an .svg plot)\n";
      return out;
    }
    out.content_type =
        path->extension() == ".svg" ? "image/svg+xml" : "application/json; charset=utf-8";
    out.file = *path;
    return out;
  });
}

}  // namespace gpa::app
