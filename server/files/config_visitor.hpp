// A config struct's fields listed once, in a visit(v, config) that serves both directions:
// v(key, member) for a value, v.section(key, fill) for a nested struct. ConfigWriter writes every
// field into a JSON object (numbers in JSON's shortest round trip, so a read gives them back to
// the bit); ConfigReader sets the fields a document names, checks each through fields::Field and
// refuses unknown keys (call allowOnly(keys) on the top level after the visit). Includes
// nlohmann-json's full header: for the .cpp files that read and write config files only.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "hardware/json/field_reader.hpp"
#include "server/files/optimizer_config_io.hpp"
#include "server/files/problem_io.hpp"

namespace gpa::server {

struct ConfigWriter {
  nlohmann::json& out;
  template <class T>
  void operator()(const char* key, const T& value) {
    out[key] = value;
  }
  void operator()(const char* key, const std::optional<double>& value) {
    out[key] = value ? nlohmann::json(*value) : nlohmann::json(nullptr);
  }
  void operator()(const char* key, const Eigen::Vector3d& value) {
    out[key] = {value.x(), value.y(), value.z()};
  }
  template <class F>
  void section(const char* key, F&& fill) {
    ConfigWriter inner{out[key] = nlohmann::json::object()};
    fill(inner);
  }
  void optimizer(const char* key, const traj::OptimizerConfig& c) {
    out[key] = nlohmann::json::parse(server::optimizerConfigJson(c));
  }
};

struct ConfigReader {
  const fields::Field& in;
  std::vector<std::string_view> keys = {};  // every key this level knows (allowOnly, after)

  std::optional<fields::Field> find(const char* key) {
    keys.emplace_back(key);
    return in.find(key);
  }
  void operator()(const char* key, double& value) {
    if (const auto f = find(key)) value = f->number();
  }
  void operator()(const char* key, int& value) {
    if (const auto f = find(key))
      value = f->integer(std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
  }
  void operator()(const char* key, std::size_t& value) {
    if (const auto f = find(key))
      value = static_cast<std::size_t>(f->integer(0, std::numeric_limits<int>::max()));
  }
  void operator()(const char* key, bool& value) {
    if (const auto f = find(key)) value = f->boolean();
  }
  void operator()(const char* key, std::optional<double>& value) {
    if (const auto f = find(key)) value = f->nullableNumber();
  }
  void operator()(const char* key, Eigen::Vector3d& value) {
    if (const auto f = find(key)) value = f->vec<3>();
  }
  template <class F>
  void section(const char* key, F&& fill) {
    if (const auto f = find(key)) {
      ConfigReader inner{f->object()};
      fill(inner);
      inner.in.allowOnly(inner.keys);
    }
  }
  void optimizer(const char* key, traj::OptimizerConfig& c) {
    if (const auto f = find(key)) c = server::problem::applyOptimizerConfig(f->object(), c);
  }
};

}  // namespace gpa::server
