#include "hardware/json/field_reader.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

namespace gpa::fields {
namespace {

using nlohmann::json;

std::string message(const std::string& path, const std::string& problem) {
  return path.empty() ? problem : path + ": " + problem;
}

std::string entries(std::size_t n) { return std::to_string(n) + (n == 1 ? " entry" : " entries"); }

std::string listed(const std::vector<std::string_view>& names) {
  std::string out;
  for (std::string_view n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// An integer of JSON (signed or unsigned) within [lo, hi].
bool integerIn(const json& v, int lo, int hi) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned() &&
      v.get<std::uint64_t>() >
          static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    return false;
  }
  const std::int64_t i = v.get<std::int64_t>();
  return i >= lo && i <= hi;
}

// A number as the messages show it: JSON's shortest round trip ("1.0", "0.05", "1e+18").
std::string numberText(double v) { return json(v).dump(); }

}  // namespace

FieldError::FieldError(std::string path, std::string problem)
    : std::invalid_argument(message(path, problem)),
      path_(std::move(path)),
      problem_(std::move(problem)) {}

Field::Field(const json& value, std::string path) : value_(&value), path_(std::move(path)) {}

std::string Field::shown() const {
  std::string s = value_->dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

void Field::fail(std::string_view problem) const { throw FieldError(path_, std::string(problem)); }

void Field::expected(std::string_view what) const {
  fail("expected " + std::string(what) + ", got " + shown());
}

bool Field::isNull() const { return value_->is_null(); }
bool Field::isObject() const { return value_->is_object(); }
bool Field::isArray() const { return value_->is_array(); }
bool Field::isString() const { return value_->is_string(); }
bool Field::isNumber() const { return value_->is_number(); }
bool Field::isBoolean() const { return value_->is_boolean(); }

// ---- Objects -----------------------------------------------------------------------------------

const Field& Field::object(std::string_view shape) const {
  if (!value_->is_object()) {
    expected(shape.empty() ? std::string("an object") : "an object " + std::string(shape));
  }
  return *this;
}

const Field& Field::allowOnly(std::initializer_list<std::string_view> known,
                              std::string_view note) const {
  return allowOnly(std::span<const std::string_view>(known.begin(), known.size()), note);
}

const Field& Field::allowOnly(std::span<const std::string_view> known,
                              std::string_view note) const {
  object();
  for (auto it = value_->begin(); it != value_->end(); ++it) {
    const std::string& key = it.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string problem = "unknown field";
    if (!note.empty()) problem.append(" ").append(note);
    problem.append(" (")
        .append(listed(std::vector<std::string_view>(known.begin(), known.end())))
        .append(")");
    failAt(key, problem);
  }
  return *this;
}

bool Field::has(std::string_view key) const {
  object();
  return value_->contains(std::string(key));
}

Field Field::operator[](std::string_view key) const {
  object();
  const auto it = value_->find(std::string(key));
  if (it == value_->end()) failAt(key, "missing required field");
  return Field(*it, pathOf(key));
}

std::optional<Field> Field::find(std::string_view key) const {
  object();
  const auto it = value_->find(std::string(key));
  if (it == value_->end()) return std::nullopt;
  return Field(*it, pathOf(key));
}

std::string Field::pathOf(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void Field::failAt(std::string_view key, std::string_view problem) const {
  throw FieldError(pathOf(key), std::string(problem));
}

double Field::numberOr(std::string_view key, double fallback) const {
  const auto f = find(key);
  return f ? f->number() : fallback;
}
double Field::positiveOr(std::string_view key, double fallback) const {
  const auto f = find(key);
  return f ? f->positive() : fallback;
}
double Field::nonNegativeOr(std::string_view key, double fallback) const {
  const auto f = find(key);
  return f ? f->nonNegative() : fallback;
}
bool Field::booleanOr(std::string_view key, bool fallback) const {
  const auto f = find(key);
  return f ? f->boolean() : fallback;
}
std::string Field::stringOr(std::string_view key, std::string fallback) const {
  const auto f = find(key);
  return f ? f->string() : std::move(fallback);
}

// ---- Arrays ------------------------------------------------------------------------------------

std::size_t Field::size(std::size_t min, std::size_t max) const {
  if (!value_->is_array()) expected("an array");
  const std::size_t n = value_->size();
  if (n > max) fail(std::to_string(n) + " entries, over the limit of " + std::to_string(max));
  if (n < min) {
    fail((min == max ? "expected " : "expected at least ") + entries(min) + ", got " +
         std::to_string(n));
  }
  return n;
}

Field Field::operator[](std::size_t index) const {
  if (!value_->is_array() || index >= value_->size()) {
    throw std::out_of_range(indexPath(index) + ": no such entry");
  }
  return Field((*value_)[index], indexPath(index));
}

std::string Field::indexPath(std::size_t index) const {
  return path_ + "[" + std::to_string(index) + "]";
}

// ---- Scalars -----------------------------------------------------------------------------------

double Field::number() const {
  if (!value_->is_number()) expected("a number");
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("must be finite, got " + shown());
  return v;
}

double Field::positive() const {
  const double v = number();
  if (!(v > 0.0)) fail("must be positive, got " + shown());
  return v;
}

double Field::nonNegative() const {
  const double v = number();
  if (v < 0.0) fail("must not be negative, got " + shown());
  return v;
}

double Field::number(double lo, double hi) const {
  const double v = number();
  if (v < lo || v > hi) {
    fail(numberText(v) + " is outside " + numberText(lo) + ".." + numberText(hi));
  }
  return v;
}

std::optional<double> Field::nullableNumber() const {
  if (value_->is_null()) return std::nullopt;
  if (!value_->is_number()) expected("a number or null");
  return number();
}

int Field::integer(int lo, int hi) const {
  if (!value_->is_number_integer()) expected("an integer");
  if (!integerIn(*value_, lo, hi)) {
    fail(value_->dump() + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  }
  return static_cast<int>(value_->get<std::int64_t>());
}

std::uint32_t Field::uint32() const {
  if (value_->is_number_unsigned()) {
    const auto u = value_->get<std::uint64_t>();
    if (u > std::numeric_limits<std::uint32_t>::max()) fail("must fit in 32 bits, got " + shown());
    return static_cast<std::uint32_t>(u);
  }
  if (value_->is_number_integer()) fail("must not be negative, got " + shown());
  expected("an unsigned integer");
}

bool Field::boolean() const {
  if (!value_->is_boolean()) expected("true or false");
  return value_->get<bool>();
}

std::string Field::string(std::size_t max_bytes) const {
  if (!value_->is_string()) expected("a string");
  const auto& s = value_->get_ref<const std::string&>();
  if (s.size() > max_bytes) {
    fail(std::to_string(s.size()) + " bytes, over the limit of " + std::to_string(max_bytes));
  }
  return s;
}

std::string Field::nonEmptyString(std::size_t max_bytes) const {
  if (!value_->is_string()) expected("a string");
  if (value_->get_ref<const std::string&>().empty()) fail("must not be empty");
  return string(max_bytes);
}

std::size_t Field::oneOf(std::initializer_list<std::string_view> choices) const {
  return oneOf(std::vector<std::string_view>(choices));
}

std::size_t Field::oneOf(const std::vector<std::string_view>& choices) const {
  if (!value_->is_string()) expected("one of " + listed(choices));
  const auto& s = value_->get_ref<const std::string&>();
  const auto it = std::find(choices.begin(), choices.end(), s);
  if (it == choices.end()) fail("\"" + s + "\" is not one of " + listed(choices));
  return static_cast<std::size_t>(it - choices.begin());
}

// ---- Vectors -----------------------------------------------------------------------------------

Eigen::VectorXd Field::numbers(std::size_t n) const {
  if (!value_->is_array() || value_->size() != n) {
    expected("an array of " + std::to_string(n) + " numbers");
  }
  Eigen::VectorXd v(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const json& e = (*value_)[i];
    // The common case without building the entry's path; its reader names it otherwise.
    const double d = e.is_number() ? e.get<double>() : 0.0;
    v(static_cast<Eigen::Index>(i)) = e.is_number() && std::isfinite(d) ? d : (*this)[i].number();
  }
  return v;
}

Eigen::VectorXi Field::integers(std::size_t n, int lo, int hi) const {
  if (!value_->is_array() || value_->size() != n) {
    expected("an array of " + std::to_string(n) + " integers");
  }
  Eigen::VectorXi v(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    const json& e = (*value_)[i];
    v(static_cast<Eigen::Index>(i)) =
        integerIn(e, lo, hi) ? static_cast<int>(e.get<std::int64_t>()) : (*this)[i].integer(lo, hi);
  }
  return v;
}

}  // namespace gpa::fields
