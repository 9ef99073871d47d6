// Reading parsed JSON documents field by field, every error naming the field's full path:
// "course[3].position[1]: expected a number, got \"x\"", "weights.tiem: unknown field (energy,
// time, ...)". A Field is a value of the document with its path; its readers check the type and
// the range and return plain C++ values, or throw FieldError, in one vocabulary for every parser
// that reads through it:
//
//   missing required field              a required key is absent
//   unknown field (a, b, c)             at the unknown key's path, with the keys allowed there
//   expected <what>, got <value>        a wrong type (the value as JSON, cut to 40 characters)
//   must be positive, got <value>       and "must not be negative", "must be finite"
//   <v> is outside <lo>..<hi>           a number or an integer out of its closed range
//   "<s>" is not one of a, b            a string outside its set
//   <n> entries, over the limit of <m>  and "<n> bytes, ..." for a string
//
// Parsing the text stays with the caller (each reports malformed JSON in its own terms); a Field
// refers to the caller's document, which must outlive it. Only the forward declarations of
// nlohmann-json are included here: the json.hpp header stays in the .cpp files that parse.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace gpa::fields {

// what(): "<path>: <problem>", or the problem alone for the document itself (an empty path).
class FieldError : public std::invalid_argument {
 public:
  FieldError(std::string path, std::string problem);
  const std::string& path() const { return path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string path_, problem_;
};

inline constexpr std::size_t kNoLimit = std::numeric_limits<std::size_t>::max();

class Field {
 public:
  // `path` names the value in errors: "" for the document itself.
  explicit Field(const nlohmann::json& value, std::string path = {});

  const std::string& path() const { return path_; }
  const nlohmann::json& value() const { return *value_; }
  // The value as JSON text, cut to 40 characters (invalid UTF-8 replaced), for messages.
  std::string shown() const;

  [[noreturn]] void fail(std::string_view problem) const;
  // "expected <what>, got <shown()>".
  [[noreturn]] void expected(std::string_view what) const;

  bool isNull() const;
  bool isObject() const;
  bool isArray() const;
  bool isString() const;
  bool isNumber() const;
  bool isBoolean() const;

  // ---- Objects ---------------------------------------------------------------------------------

  // Checks that the value is an object; `shape` is added to the message ("an object {p, q}").
  const Field& object(std::string_view shape = {}) const;
  // object(), and every key one of `known`: else "<path>.<key>: unknown field[ <note>] (known)".
  const Field& allowOnly(std::initializer_list<std::string_view> known,
                         std::string_view note = {}) const;
  const Field& allowOnly(std::span<const std::string_view> known, std::string_view note = {}) const;
  bool has(std::string_view key) const;                   // object() first
  Field operator[](std::string_view key) const;           // required: "missing required field"
  std::optional<Field> find(std::string_view key) const;  // optional
  // The path of a key of this object (present or not), and a failure there.
  std::string pathOf(std::string_view key) const;
  [[noreturn]] void failAt(std::string_view key, std::string_view problem) const;

  // Optional keys with defaults (the key's reader when present).
  double numberOr(std::string_view key, double fallback) const;
  double positiveOr(std::string_view key, double fallback) const;
  double nonNegativeOr(std::string_view key, double fallback) const;
  bool booleanOr(std::string_view key, bool fallback) const;
  std::string stringOr(std::string_view key, std::string fallback) const;

  // ---- Arrays ----------------------------------------------------------------------------------

  // Checks that the value is an array of min..max entries and returns its size ("expected N
  // entries, got M", "expected at least N entries, got M", "M entries, over the limit of N").
  std::size_t size(std::size_t min = 0, std::size_t max = kNoLimit) const;
  Field operator[](std::size_t index) const;  // within size()
  // Calls f(Field) for each entry, in order, after size(min, max).
  template <class F>
  void each(F&& f, std::size_t min = 0, std::size_t max = kNoLimit) const {
    const std::size_t n = size(min, max);
    for (std::size_t i = 0; i < n; ++i) f((*this)[i]);
  }

  // ---- Scalars ---------------------------------------------------------------------------------

  double number() const;                         // finite
  double positive() const;                       // > 0
  double nonNegative() const;                    // >= 0
  double number(double lo, double hi) const;     // in [lo, hi]
  std::optional<double> nullableNumber() const;  // null: none
  int integer(int lo, int hi) const;             // in [lo, hi]
  std::uint32_t uint32() const;
  bool boolean() const;
  std::string string(std::size_t max_bytes = kNoLimit) const;
  std::string nonEmptyString(std::size_t max_bytes = kNoLimit) const;
  // The index in `choices` of the string: "\"s\" is not one of a, b" (or "expected one of a, b").
  std::size_t oneOf(std::initializer_list<std::string_view> choices) const;
  // oneOf over (name, value) pairs, giving the value.
  template <class T>
  T oneOf(std::initializer_list<std::pair<std::string_view, T>> choices) const {
    std::vector<std::string_view> names;
    for (const auto& c : choices) names.push_back(c.first);
    return (choices.begin() + oneOf(names))->second;
  }
  std::size_t oneOf(const std::vector<std::string_view>& choices) const;

  // ---- Vectors ---------------------------------------------------------------------------------

  // An array of exactly n numbers ("expected an array of n numbers, got ..."), each finite.
  Eigen::VectorXd numbers(std::size_t n) const;
  template <int N>
  Eigen::Matrix<double, N, 1> vec() const {
    return numbers(static_cast<std::size_t>(N));
  }
  // An array of exactly n integers, each in [lo, hi].
  Eigen::VectorXi integers(std::size_t n, int lo, int hi) const;

 private:
  std::string indexPath(std::size_t index) const;

  const nlohmann::json* value_;
  std::string path_;
};

}  // namespace gpa::fields
