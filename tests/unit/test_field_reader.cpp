// The JSON field reader: every reader's value and every error message, with the full path of the
// field (nested objects and arrays), required and optional fields, unknown fields.
#include <gtest/gtest.h>

#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "hardware/json/field_reader.hpp"

namespace {

using gpa::fields::Field;
using gpa::fields::FieldError;
using nlohmann::json;

// The message a read throws ("(no error)" when it throws none).
std::string errorOf(const std::function<void()>& read) {
  try {
    read();
  } catch (const FieldError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(FieldReader, ErrorsCarryThePathAndTheProblemApart) {
  const json doc = json::parse(R"({"a": {"b": [1, "x"]}})");
  try {
    Field(doc)["a"]["b"][1].number();
    FAIL() << "no error";
  } catch (const FieldError& e) {
    EXPECT_EQ(e.path(), "a.b[1]");
    EXPECT_EQ(e.problem(), "expected a number, got \"x\"");
    EXPECT_EQ(std::string(e.what()), "a.b[1]: expected a number, got \"x\"");
  }
  // The document itself has no path: the problem alone.
  const json list = json::array();
  EXPECT_EQ(errorOf([&] { Field(list).object(); }), "expected an object, got []");
  // A root path names the document.
  EXPECT_EQ(errorOf([&] { Field(list, "optimizer").object(); }),
            "optimizer: expected an object, got []");
  EXPECT_EQ(errorOf([&] { Field(list, "x").fail("custom"); }), "x: custom");
  EXPECT_EQ(Field(doc)["a"]["b"].path(), "a.b");
  EXPECT_EQ(Field(doc, "problem")["a"]["b"][0].path(), "problem.a.b[0]");
}

TEST(FieldReader, DeepPathsThroughObjectsAndArrays) {
  const json doc = json::parse(R"({"course": [{}, {}, {}, {"position": [1, "x", 3]}]})");
  const Field root(doc);
  EXPECT_EQ(errorOf([&] { root["course"][3]["position"].vec<3>(); }),
            "course[3].position[1]: expected a number, got \"x\"");
  const json nested = json::parse(R"({"a": [[0, 1], [2, [3, {"b": {"c": true}}]]]})");
  EXPECT_EQ(errorOf([&] { Field(nested)["a"][1][1][1]["b"]["c"].number(); }),
            "a[1][1][1].b.c: expected a number, got true");
  EXPECT_EQ(errorOf([&] { (void)Field(nested)["a"][1][1][1]["b"]["d"]; }),
            "a[1][1][1].b.d: missing required field");
}

TEST(FieldReader, ObjectsRequiredOptionalAndUnknownFields) {
  const json doc = json::parse(R"({"p": [0, 0, 1], "w": {"time": 2, "tiem": 1}, "n": null})");
  const Field root(doc);
  EXPECT_TRUE(root.has("p"));
  EXPECT_FALSE(root.has("q"));
  EXPECT_TRUE(root.find("p").has_value());
  EXPECT_FALSE(root.find("q").has_value());
  EXPECT_EQ(root.find("w")->path(), "w");
  EXPECT_EQ(errorOf([&] { root["q"]; }), "q: missing required field");
  EXPECT_EQ(errorOf([&] { root["w"]["energy"]; }), "w.energy: missing required field");
  EXPECT_EQ(errorOf([&] { root.failAt("q", "must be given with p"); }), "q: must be given with p");
  EXPECT_EQ(root.pathOf("q"), "q");
  EXPECT_EQ(root["w"].pathOf("q"), "w.q");
  // Unknown fields: at the unknown key's path, with the keys allowed there.
  EXPECT_EQ(errorOf([&] { root.allowOnly({"p", "w", "n"}); }), "(no error)");
  EXPECT_EQ(errorOf([&] {
              root["w"].allowOnly({"energy", "time"});
            }),
            "w.tiem: unknown field (energy, time)");
  EXPECT_EQ(errorOf([&] {
              root["w"].allowOnly({"energy", "time"}, "for a weight");
            }),
            "w.tiem: unknown field for a weight (energy, time)");
  EXPECT_EQ(errorOf([&] { root.allowOnly({"p"}); }), "n: unknown field (p)");
  // Object checks on other types.
  EXPECT_EQ(errorOf([&] { root["p"].object(); }), "p: expected an object, got [0,0,1]");
  EXPECT_EQ(errorOf([&] { root["p"].object("{x, y}"); }),
            "p: expected an object {x, y}, got [0,0,1]");
  EXPECT_EQ(errorOf([&] { root["p"].allowOnly({"x"}); }), "p: expected an object, got [0,0,1]");
  EXPECT_EQ(errorOf([&] { root["p"].has("x"); }), "p: expected an object, got [0,0,1]");
  EXPECT_EQ(errorOf([&] { root["p"].find("x"); }), "p: expected an object, got [0,0,1]");
  EXPECT_EQ(errorOf([&] { root["n"]["x"]; }), "n: expected an object, got null");
}

TEST(FieldReader, OptionalFieldsTakeTheirDefaults) {
  const json doc = json::parse(R"({"x": 2.5, "flag": true, "name": "n", "bad": "s", "neg": -1})");
  const Field root(doc);
  EXPECT_EQ(root.numberOr("x", 7.0), 2.5);
  EXPECT_EQ(root.numberOr("y", 7.0), 7.0);
  EXPECT_EQ(root.positiveOr("x", 7.0), 2.5);
  EXPECT_EQ(root.positiveOr("y", 7.0), 7.0);
  EXPECT_EQ(root.nonNegativeOr("x", 7.0), 2.5);
  EXPECT_EQ(root.nonNegativeOr("y", 7.0), 7.0);
  EXPECT_TRUE(root.booleanOr("flag", false));
  EXPECT_FALSE(root.booleanOr("other", false));
  EXPECT_EQ(root.stringOr("name", "d"), "n");
  EXPECT_EQ(root.stringOr("other", "d"), "d");
  // A present field is read with its checks: the default does not hide a bad value.
  EXPECT_EQ(errorOf([&] { root.numberOr("bad", 1.0); }), "bad: expected a number, got \"s\"");
  EXPECT_EQ(errorOf([&] { root.positiveOr("neg", 1.0); }), "neg: must be positive, got -1");
  EXPECT_EQ(errorOf([&] { root.nonNegativeOr("neg", 1.0); }), "neg: must not be negative, got -1");
  EXPECT_EQ(errorOf([&] { root.booleanOr("bad", true); }),
            "bad: expected true or false, got \"s\"");
  EXPECT_EQ(errorOf([&] { root.stringOr("x", "d"); }), "x: expected a string, got 2.5");
}

TEST(FieldReader, Numbers) {
  const json doc =
      json::parse(R"({"a": 1.5, "i": 2, "z": 0, "n": -0.25, "s": "1", "b": false, "o": {}})");
  const Field root(doc);
  EXPECT_EQ(root["a"].number(), 1.5);
  EXPECT_EQ(root["i"].number(), 2.0);
  EXPECT_EQ(root["a"].positive(), 1.5);
  EXPECT_EQ(root["z"].nonNegative(), 0.0);
  EXPECT_EQ(root["a"].number(1.5, 1.5), 1.5);
  EXPECT_EQ(errorOf([&] { root["s"].number(); }), "s: expected a number, got \"1\"");
  EXPECT_EQ(errorOf([&] { root["b"].number(); }), "b: expected a number, got false");
  EXPECT_EQ(errorOf([&] { root["o"].number(); }), "o: expected a number, got {}");
  EXPECT_EQ(errorOf([&] { root["z"].positive(); }), "z: must be positive, got 0");
  EXPECT_EQ(errorOf([&] { root["n"].positive(); }), "n: must be positive, got -0.25");
  EXPECT_EQ(errorOf([&] { root["n"].nonNegative(); }), "n: must not be negative, got -0.25");
  EXPECT_EQ(errorOf([&] { root["s"].positive(); }), "s: expected a number, got \"1\"");
  // A closed range: both ends belong to it; the numbers as JSON writes them.
  EXPECT_EQ(root["z"].number(0.0, 1.0), 0.0);
  EXPECT_EQ(errorOf([&] { root["a"].number(0.0, 1.0); }), "a: 1.5 is outside 0.0..1.0");
  EXPECT_EQ(errorOf([&] { root["i"].number(0.0, 1.0); }), "i: 2.0 is outside 0.0..1.0");
  EXPECT_EQ(errorOf([&] { root["n"].number(0.05, 1e18); }), "n: -0.25 is outside 0.05..1e+18");
  // Values that parsed JSON cannot hold, built in code, are refused too.
  const json inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(errorOf([&] { Field(inf, "v").number(); }), "v: must be finite, got null");
  const json nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(errorOf([&] { Field(nan, "v").positive(); }), "v: must be finite, got null");
}

TEST(FieldReader, NullableNumbers) {
  const json doc = json::parse(R"({"a": 3, "n": null, "s": "x"})");
  const Field root(doc);
  EXPECT_EQ(root["a"].nullableNumber(), std::optional<double>(3.0));
  EXPECT_EQ(root["n"].nullableNumber(), std::nullopt);
  EXPECT_EQ(errorOf([&] { root["s"].nullableNumber(); }),
            "s: expected a number or null, got \"x\"");
  EXPECT_TRUE(root["n"].isNull());
  EXPECT_FALSE(root["a"].isNull());
}

TEST(FieldReader, Integers) {
  const json doc = json::parse(
      R"({"a": 5, "neg": -3, "f": 1.5, "one": 1.0, "s": "2", "big": 18446744073709551615, "zero": 0})");
  const Field root(doc);
  EXPECT_EQ(root["a"].integer(0, 20), 5);
  EXPECT_EQ(root["neg"].integer(-3, 3), -3);
  EXPECT_EQ(root["a"].integer(5, 5), 5);
  EXPECT_EQ(errorOf([&] { root["a"].integer(0, 4); }), "a: 5 is outside 0..4");
  EXPECT_EQ(errorOf([&] { root["neg"].integer(0, 20); }), "neg: -3 is outside 0..20");
  // An unsigned zero below a positive minimum.
  EXPECT_EQ(errorOf([&] { root["zero"].integer(1, 64); }), "zero: 0 is outside 1..64");
  EXPECT_EQ(errorOf([&] { root["f"].integer(0, 20); }), "f: expected an integer, got 1.5");
  EXPECT_EQ(errorOf([&] { root["one"].integer(0, 20); }), "one: expected an integer, got 1.0");
  EXPECT_EQ(errorOf([&] { root["s"].integer(0, 20); }), "s: expected an integer, got \"2\"");
  EXPECT_EQ(errorOf([&] { root["big"].integer(0, 1000000); }),
            "big: 18446744073709551615 is outside 0..1000000");
}

TEST(FieldReader, UnsignedThirtyTwoBitIntegers) {
  const json doc = json::parse(
      R"({"max": 4294967295, "over": 4294967296, "neg": -1, "f": 1.5, "s": "a", "n": null})");
  const Field root(doc);
  EXPECT_EQ(root["max"].uint32(), std::numeric_limits<std::uint32_t>::max());
  EXPECT_EQ(errorOf([&] { root["over"].uint32(); }), "over: must fit in 32 bits, got 4294967296");
  EXPECT_EQ(errorOf([&] { root["neg"].uint32(); }), "neg: must not be negative, got -1");
  EXPECT_EQ(errorOf([&] { root["f"].uint32(); }), "f: expected an unsigned integer, got 1.5");
  EXPECT_EQ(errorOf([&] { root["s"].uint32(); }), "s: expected an unsigned integer, got \"a\"");
  EXPECT_EQ(errorOf([&] { root["n"].uint32(); }), "n: expected an unsigned integer, got null");
}

TEST(FieldReader, BooleansAndStrings) {
  const json doc = json::parse(R"({"t": true, "one": 1, "s": "abc", "e": "", "n": 3})");
  const Field root(doc);
  EXPECT_TRUE(root["t"].boolean());
  EXPECT_TRUE(root["t"].isBoolean());
  EXPECT_EQ(errorOf([&] { root["one"].boolean(); }), "one: expected true or false, got 1");
  EXPECT_EQ(root["s"].string(), "abc");
  EXPECT_EQ(root["s"].string(3), "abc");
  EXPECT_EQ(root["e"].string(), "");
  EXPECT_EQ(root["s"].nonEmptyString(), "abc");
  EXPECT_EQ(errorOf([&] { root["s"].string(2); }), "s: 3 bytes, over the limit of 2");
  EXPECT_EQ(errorOf([&] { root["s"].nonEmptyString(2); }), "s: 3 bytes, over the limit of 2");
  EXPECT_EQ(errorOf([&] { root["e"].nonEmptyString(); }), "e: must not be empty");
  EXPECT_EQ(errorOf([&] { root["n"].string(); }), "n: expected a string, got 3");
  EXPECT_EQ(errorOf([&] { root["n"].nonEmptyString(); }), "n: expected a string, got 3");
}

TEST(FieldReader, LongAndInvalidValuesAreShownCut) {
  const json doc = {{"s", std::string(100, 'a')}, {"bad", std::string("\xff\xfe")}};
  const Field root(doc);
  EXPECT_EQ(root["s"].shown(), "\"" + std::string(36, 'a') + "...");
  EXPECT_EQ(errorOf([&] { root["s"].number(); }),
            "s: expected a number, got \"" + std::string(36, 'a') + "...");
  // Invalid UTF-8 is replaced, never thrown on.
  EXPECT_EQ(root["bad"].shown(), "\"\xEF\xBF\xBD\xEF\xBF\xBD\"");
  EXPECT_EQ(errorOf([&] { root["s"].expected("a colour"); }),
            "s: expected a colour, got \"" + std::string(36, 'a') + "...");
}

TEST(FieldReader, Enums) {
  const json doc = json::parse(R"({"form": "iros2021", "bad": "cone", "n": 3})");
  const Field root(doc);
  EXPECT_EQ(root["form"].oneOf({"ratio", "iros2021"}), 1u);
  enum class Form { kRatio, kIros };
  EXPECT_EQ(root["form"].oneOf<Form>({{"ratio", Form::kRatio}, {"iros2021", Form::kIros}}),
            Form::kIros);
  EXPECT_EQ(errorOf([&] {
              root["bad"].oneOf({"ratio", "iros2021"});
            }),
            "bad: \"cone\" is not one of ratio, iros2021");
  EXPECT_EQ(errorOf([&] {
              root["n"].oneOf({"ratio", "iros2021"});
            }),
            "n: expected one of ratio, iros2021, got 3");
  EXPECT_EQ(errorOf([&] {
              root["bad"].oneOf<Form>({{"ratio", Form::kRatio}});
            }),
            "bad: \"cone\" is not one of ratio");
}

TEST(FieldReader, ArraysOfFixedAndBoundedLength) {
  const json doc = json::parse(R"({"l": [10, 20, 30], "e": [], "o": {"k": 1}})");
  const Field root(doc);
  EXPECT_EQ(root["l"].size(), 3u);
  EXPECT_EQ(root["l"].size(3, 3), 3u);
  EXPECT_EQ(root["l"].size(1, 3), 3u);
  EXPECT_EQ(root["e"].size(), 0u);
  EXPECT_EQ(errorOf([&] { root["l"].size(4, 4); }), "l: expected 4 entries, got 3");
  EXPECT_EQ(errorOf([&] { root["l"].size(1, 1); }), "l: 3 entries, over the limit of 1");
  EXPECT_EQ(errorOf([&] { root["e"].size(1); }), "e: expected at least 1 entry, got 0");
  EXPECT_EQ(errorOf([&] { root["e"].size(2); }), "e: expected at least 2 entries, got 0");
  EXPECT_EQ(errorOf([&] { root["l"].size(0, 2); }), "l: 3 entries, over the limit of 2");
  EXPECT_EQ(errorOf([&] { root["o"].size(); }), "o: expected an array, got {\"k\":1}");
  EXPECT_EQ(root["l"][2].path(), "l[2]");
  EXPECT_EQ(root["l"][2].integer(0, 100), 30);
  EXPECT_THROW(root["l"][3], std::out_of_range);  // past the end: a programming error, not input's
  // each: every entry in order, after the length check.
  std::vector<std::string> paths;
  root["l"].each(
      [&](const Field& f) { paths.push_back(f.path() + "=" + std::to_string(f.integer(0, 100))); });
  EXPECT_EQ(paths, (std::vector<std::string>{"l[0]=10", "l[1]=20", "l[2]=30"}));
  EXPECT_EQ(errorOf([&] { root["l"].each([](const Field&) {}, 0, 2); }),
            "l: 3 entries, over the limit of 2");
  EXPECT_EQ(errorOf([&] { root["l"].each([](const Field& f) { f.integer(0, 15); }); }),
            "l[1]: 20 is outside 0..15");
}

TEST(FieldReader, EigenVectors) {
  const json doc =
      json::parse(R"({"p": [1, 2.5, -3], "short": [1, 2], "x": [1, "y", 3], "big": [0, 1e300, 2],
                                   "v": [1, -2, 3], "vf": [1, 2.5, 3], "vr": [1, 2000000, 3], "s": "abc"})");
  const Field root(doc);
  EXPECT_EQ(root["p"].vec<3>(), Eigen::Vector3d(1.0, 2.5, -3.0));
  EXPECT_EQ(root["short"].vec<2>(), Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(root["p"].numbers(3), Eigen::Vector3d(1.0, 2.5, -3.0));
  EXPECT_EQ(root["big"].vec<3>()(1), 1e300);
  EXPECT_EQ(errorOf([&] { root["short"].vec<3>(); }),
            "short: expected an array of 3 numbers, got [1,2]");
  EXPECT_EQ(errorOf([&] { root["s"].vec<3>(); }), "s: expected an array of 3 numbers, got \"abc\"");
  EXPECT_EQ(errorOf([&] { root["x"].vec<3>(); }), "x[1]: expected a number, got \"y\"");
  EXPECT_EQ(root["v"].integers(3, -5, 5), Eigen::Vector3i(1, -2, 3));
  EXPECT_EQ(errorOf([&] { root["short"].integers(3, -5, 5); }),
            "short: expected an array of 3 integers, got [1,2]");
  EXPECT_EQ(errorOf([&] { root["vf"].integers(3, -5, 5); }), "vf[1]: expected an integer, got 2.5");
  EXPECT_EQ(errorOf([&] { root["vr"].integers(3, -1000000, 1000000); }),
            "vr[1]: 2000000 is outside -1000000..1000000");
  EXPECT_EQ(errorOf([&] { root["v"].integers(3, 0, 5); }), "v[1]: -2 is outside 0..5");
}

TEST(FieldReader, TypePredicates) {
  const json doc = json::parse(R"({"o": {}, "a": [], "s": "", "n": 1, "b": false, "z": null})");
  const Field root(doc);
  EXPECT_TRUE(root["o"].isObject() && !root["o"].isArray());
  EXPECT_TRUE(root["a"].isArray() && !root["a"].isObject());
  EXPECT_TRUE(root["s"].isString() && !root["s"].isNumber());
  EXPECT_TRUE(root["n"].isNumber() && !root["n"].isBoolean());
  EXPECT_TRUE(root["b"].isBoolean() && !root["b"].isNull());
  EXPECT_TRUE(root["z"].isNull() && !root["z"].isString());
  EXPECT_EQ(&root["o"].value(), &doc["o"]);
}

}  // namespace
