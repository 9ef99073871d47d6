#include "server/onboard/app/experiment_results.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace gpa::app {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

bool plainName(const std::string& s) {
  return !s.empty() && s.size() <= 255 && s.front() != '.' &&
         s.find_first_of("/\\") == std::string::npos && s.find('\0') == std::string::npos;
}

bool isPlot(const fs::path& p) { return p.extension() == ".svg"; }

std::string percentEncoded(const std::string& s) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : s) {
    if (std::isalnum(c) || c == '-' || c == '_' || c == '.' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

// The summary of one experiment folder (throws on a data.json that is not an experiment's).
json summary(const std::string& name, const fs::path& folder) {
  std::ifstream in(folder / "data.json");
  if (!in) throw std::runtime_error("data.json cannot be read");
  const json data = json::parse(in);  // throws json::parse_error naming the byte
  if (!data.is_object() || !data.contains("experiment") || !data.contains("metrics") ||
      !data.at("metrics").is_array())
    throw std::runtime_error("data.json has no \"experiment\" and \"metrics\": not gpa-eval's");
  json metrics = json::array();
  for (const json& m : data.at("metrics")) {
    json entry = m;
    if (entry.contains("arms"))
      for (json& arm : entry.at("arms")) arm.erase("values");
    metrics.push_back(std::move(entry));
  }
  json arms = json::array();
  for (const json& a : data.value("arms", json::array()))
    arms.push_back({{"label", a.value("label", "")},
                    {"operator", a.value("operator", "")},
                    {"planner", a.value("planner", "")},
                    {"trials", a.contains("trials") ? a.at("trials").size() : 0}});
  std::vector<std::string> plots;
  for (const fs::directory_entry& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && isPlot(e.path()) && plainName(e.path().filename().string()))
      plots.push_back(e.path().filename().string());
  std::sort(plots.begin(), plots.end());
  json plot_list = json::array();
  for (const std::string& p : plots)
    plot_list.push_back({{"file", p}, {"url", experimentFileUrl(name, p)}});
  const json budget = data.contains("operator_config") && data.at("operator_config").is_object()
                          ? data.at("operator_config").value("budget", json::object())
                          : json::object();
  return {{"name", name},
          {"experiment", data.at("experiment")},
          {"title", data.value("title", "")},
          {"scenario", data.value("scenario", "")},
          {"seeds", data.value("seeds", 0)},
          {"seed", data.value("seed", 0)},
          {"time_limit_s", data.value("time_limit_s", json())},
          {"wall_time_s", data.value("wall_time_s", json())},
          {"note", data.value("note", "")},
          {"budget", budget},
          {"arms", arms},
          {"metrics", metrics},
          {"plots", plot_list},
          {"data_url", experimentFileUrl(name, "data.json")}};
}

}  // namespace

std::string experimentFileUrl(const std::string& name, const std::string& file) {
  return "/experiments/file?name=" + percentEncoded(name) + "&file=" + percentEncoded(file);
}

json listExperiments(const fs::path& dir) {
  struct Found {
    std::string name;
    fs::file_time_type written;
    fs::path folder;
  };
  std::vector<Found> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!plainName(name) || !it->is_directory(ec)) continue;
    const fs::path data = it->path() / "data.json";
    std::error_code time_ec;
    const fs::file_time_type written = fs::last_write_time(data, time_ec);
    if (time_ec) continue;  // a folder without data.json is not an experiment's
    found.push_back({name, written, it->path()});
  }
  std::sort(found.begin(), found.end(), [](const Found& a, const Found& b) {
    return a.written != b.written ? a.written > b.written : a.name < b.name;
  });
  json out = json::array();
  for (const Found& f : found) {
    try {
      out.push_back(summary(f.name, f.folder));
    } catch (const std::exception& e) {
      out.push_back({{"name", f.name}, {"error", f.name + "/data.json: " + e.what()}});
    }
  }
  return out;
}

std::optional<fs::path> experimentFile(const fs::path& dir, const std::string& name,
                                       const std::string& file) {
  if (!plainName(name) || !plainName(file)) return std::nullopt;
  if (file != "data.json" && !isPlot(fs::path(file))) return std::nullopt;
  const fs::path folder = dir / name;
  std::error_code ec;
  if (!fs::is_regular_file(folder / "data.json", ec)) return std::nullopt;
  const fs::path path = folder / file;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  return path;
}

}  // namespace gpa::app
