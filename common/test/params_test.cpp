#include "apo/common/params.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "test_helpers.hpp"

namespace apo {
namespace {

using nlohmann::json;
using test::thrown_message;
using ::testing::HasSubstr;

struct SegmenterParams {
  double threshold = 12.5;
  double settle_time_s = 0.5;
  float gain = 1.0F;
  int window = 3;
  bool enabled = false;
  std::string topic = "apo/camera/image";
  std::vector<double> weights{1.0};
};

// Present keys overwrite the fields, with each supported type.
TEST(ParamReaderTest, ReadsPresentKeys) {
  SegmenterParams p;
  ParamReader r(json{{"threshold", 3.5},
                     {"gain", 2},
                     {"window", 7},
                     {"enabled", true},
                     {"topic", "x/y"},
                     {"weights", {0.25, 0.75}}},
                "segmenter.json");
  EXPECT_TRUE(r.read("threshold", p.threshold));
  r.read("gain", p.gain);
  r.read("window", p.window);
  r.read("enabled", p.enabled);
  r.read("topic", p.topic);
  r.read("weights", p.weights);
  r.finish();
  EXPECT_EQ(p.threshold, 3.5);
  EXPECT_EQ(p.gain, 2.0F);
  EXPECT_EQ(p.window, 7);
  EXPECT_TRUE(p.enabled);
  EXPECT_EQ(p.topic, "x/y");
  EXPECT_EQ(p.weights, (std::vector<double>{0.25, 0.75}));
}

// A missing key keeps the field's default and read() says it was absent.
TEST(ParamReaderTest, MissingKeyKeepsDefault) {
  SegmenterParams p;
  ParamReader r(json::object(), "segmenter.json");
  EXPECT_FALSE(r.read("threshold", p.threshold));
  EXPECT_FALSE(r.read("topic", p.topic));
  r.finish();
  EXPECT_EQ(p.threshold, 12.5);
  EXPECT_EQ(p.topic, "apo/camera/image");
}

// A wrong type names the source, the key, the expected and the actual type.
TEST(ParamReaderTest, WrongTypeNamesSourceKeyAndTypes) {
  SegmenterParams p;
  ParamReader r(json{{"threshold", "high"}}, "segmenter.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("threshold", p.threshold); }),
            "segmenter.json: key \"threshold\": expected number, got string");
}

// A boolean field rejects a number.
TEST(ParamReaderTest, BoolRejectsNumber) {
  bool value = false;
  ParamReader r(json{{"enabled", 1}}, "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("enabled", value); }),
            "s.json: key \"enabled\": expected boolean, got number");
}

// An int field rejects a number with a fraction.
TEST(ParamReaderTest, IntRejectsNonIntegerNumber) {
  int value = 0;
  ParamReader r(json{{"window", 2.5}}, "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("window", value); }),
            "s.json: key \"window\": expected integer, got number 2.5");
}

// An int field accepts an integral number written with a fraction part.
TEST(ParamReaderTest, IntAcceptsIntegralFloat) {
  int value = 0;
  ParamReader r(json{{"window", 4.0}}, "s.json");
  r.read("window", value);
  EXPECT_EQ(value, 4);
}

// An int field rejects values outside int's range.
TEST(ParamReaderTest, IntRejectsOutOfRange) {
  int value = 0;
  ParamReader r(json{{"window", 3000000000LL}, {"low", -3000000000LL}}, "s.json");
  EXPECT_THAT(thrown_message<ParamError>([&] { r.read("window", value); }),
              HasSubstr("key \"window\": integer 3000000000 out of range"));
  EXPECT_THAT(thrown_message<ParamError>([&] { r.read("low", value); }),
              HasSubstr("key \"low\": integer -3000000000 out of range"));
}

// An unsigned 64-bit field rejects negative numbers and accepts the full range.
TEST(ParamReaderTest, Uint64RejectsNegative) {
  std::uint64_t value = 0;
  ParamReader r(json{{"id", -1}, {"big", std::numeric_limits<std::uint64_t>::max()}}, "s.json");
  EXPECT_THAT(thrown_message<ParamError>([&] { r.read("id", value); }),
              HasSubstr("key \"id\": integer -1 out of range"));
  r.read("big", value);
  EXPECT_EQ(value, std::numeric_limits<std::uint64_t>::max());
}

// A float field rejects numbers beyond float's range.
TEST(ParamReaderTest, FloatRejectsOutOfRange) {
  float value = 0.0F;
  ParamReader r(json{{"gain", 1e300}}, "s.json");
  EXPECT_THAT(thrown_message<ParamError>([&] { r.read("gain", value); }),
              HasSubstr("key \"gain\": number 1e+300 out of range for float"));
}

// Non-finite numbers (possible in a document built in code) are rejected.
TEST(ParamReaderTest, RejectsNonFiniteNumber) {
  double value = 0.0;
  ParamReader r(json{{"threshold", std::nan("")}}, "s.json");
  EXPECT_THAT(thrown_message<ParamError>([&] { r.read("threshold", value); }),
              HasSubstr("key \"threshold\": expected a finite number"));
}

// An element of a number array that is not a number is named by its index.
TEST(ParamReaderTest, VectorElementErrorNamesIndex) {
  std::vector<double> weights;
  ParamReader r(json{{"weights", {1.0, "two"}}}, "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("weights", weights); }),
            "s.json: key \"weights[1]\": expected number, got string");
}

// A vector field rejects a scalar.
TEST(ParamReaderTest, VectorRejectsScalar) {
  std::vector<double> weights;
  ParamReader r(json{{"weights", 1.0}}, "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("weights", weights); }),
            "s.json: key \"weights\": expected array of numbers, got number");
}

// An Eigen::Vector3d field needs exactly three numbers.
TEST(ParamReaderTest, Vector3RequiresThreeNumbers) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  ParamReader r(json{{"good", {1, 2, 3}}, {"short", {1, 2}}}, "s.json");
  r.read("good", p);
  EXPECT_EQ(p, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(thrown_message<ParamError>([&] { r.read("short", p); }),
            "s.json: key \"short\": expected array of 3 numbers, got array of 2 elements");
}

// require() rejects a missing key.
TEST(ParamReaderTest, RequireRejectsMissingKey) {
  double value = 0.0;
  ParamReader r(json::object(), "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.require("threshold", value); }),
            "s.json: key \"threshold\": missing required key");
}

// finish() rejects an unknown key and lists the accepted ones.
TEST(ParamReaderTest, FinishRejectsUnknownKeyListingAccepted) {
  SegmenterParams p;
  ParamReader r(json{{"treshold", 1.0}}, "segmenter.json");
  r.read("threshold", p.threshold);
  r.read("settle_time_s", p.settle_time_s);
  EXPECT_EQ(thrown_message<ParamError>([&] { r.finish(); }),
            "segmenter.json: unknown key \"treshold\" (accepted: settle_time_s, threshold)");
}

// Keys of a nested object are reported with the parent's key as prefix.
TEST(ParamReaderTest, NestedObjectKeysCarryParentPath) {
  double value = 0.0;
  ParamReader r(json{{"topics", {{"rate_hz", "fast"}}}}, "s.json");
  ParamReader topics = r.object("topics");
  EXPECT_EQ(thrown_message<ParamError>([&] { topics.read("rate_hz", value); }),
            "s.json: key \"topics.rate_hz\": expected number, got string");
}

// The root's finish() also checks the keys of nested objects.
TEST(ParamReaderTest, FinishChecksNestedObjects) {
  double value = 0.0;
  ParamReader r(json{{"topics", {{"rate_hz", 1.0}, {"extra", 2}}}}, "s.json");
  r.object("topics").read("rate_hz", value);
  EXPECT_EQ(thrown_message<ParamError>([&] { r.finish(); }),
            "s.json: unknown key \"topics.extra\" (accepted in \"topics\": rate_hz)");
}

// A missing nested object reads as empty, keeping defaults.
TEST(ParamReaderTest, MissingNestedObjectKeepsDefaults) {
  double value = 4.0;
  ParamReader r(json::object(), "s.json");
  EXPECT_FALSE(r.object("topics").read("rate_hz", value));
  r.finish();
  EXPECT_EQ(value, 4.0);
}

// object() rejects a value that is not an object.
TEST(ParamReaderTest, ObjectRejectsNonObject) {
  ParamReader r(json{{"topics", {1, 2}}}, "s.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.object("topics"); }),
            "s.json: key \"topics\": expected object, got array of 2 elements");
}

// Readers of an array of objects report keys as `key[i].field`.
TEST(ParamReaderTest, ArrayElementsCarryIndexPath) {
  ParamReader r(json{{"faces", {{{"name", "a"}}, {{"name", 3}}}}}, "m.json");
  std::vector<ParamReader> faces = r.array("faces");
  ASSERT_EQ(faces.size(), 2U);
  std::string name;
  faces[0].read("name", name);
  EXPECT_EQ(name, "a");
  EXPECT_EQ(thrown_message<ParamError>([&] { faces[1].read("name", name); }),
            "m.json: key \"faces[1].name\": expected string, got number");
}

// An array element that is not an object is named by its index.
TEST(ParamReaderTest, ArrayRejectsNonObjectElement) {
  ParamReader r(json{{"faces", {json::object(), 5}}}, "m.json");
  EXPECT_EQ(thrown_message<ParamError>([&] { r.array("faces"); }),
            "m.json: key \"faces[1]\": expected object, got number 5");
}

// fail() builds messages with the reader's path and an index suffix.
TEST(ParamReaderTest, FailNamesPathWithIndex) {
  ParamReader r(json{{"faces", {{{"loop", {0, 1, 40}}}}}}, "m.json");
  ParamReader face = r.array("faces")[0];
  EXPECT_EQ(thrown_message<ParamError>([&] { face.fail("loop[2]", "out of range"); }),
            "m.json: key \"faces[0].loop[2]\": out of range");
}

// The document must be an object.
TEST(ParamReaderTest, ConstructorRejectsNonObject) {
  EXPECT_EQ(thrown_message<ParamError>([] { ParamReader(json::array(), "s.json"); }),
            "s.json: expected a JSON object, got array of 0 elements");
}

// A syntax error is reported with its line and column.
TEST(ParseJsonTest, ReportsPositionOfSyntaxError) {
  EXPECT_THAT(
      thrown_message<ParamError>([] { parse_json("{\n  \"a\": 1,\n  \"b\" 2\n}", "x.json"); }),
      HasSubstr("x.json: parse error at line 3, column 7"));
}

// A number beyond a double is a ParamError naming the file, not nlohmann's out_of_range
// (found by tests/fuzz: fuzz_json, regressions/json/number-overflow).
TEST(ParseJsonTest, RejectsNumberOverflow) {
  EXPECT_EQ(thrown_message<ParamError>([] { parse_json(R"({"threshold": 333E307})", "x.json"); }),
            "x.json: number overflow parsing '333E307'");
}

// Duplicate keys in one object are rejected.
TEST(ParseJsonTest, RejectsDuplicateKeys) {
  EXPECT_EQ(thrown_message<ParamError>(
                [] { parse_json(R"({"a": 1, "b": {"a": 2}, "a": 3})", "x.json"); }),
            "x.json: duplicate key \"a\"");
}

// The same key in different objects is fine.
TEST(ParseJsonTest, AcceptsSameKeyInDifferentObjects) {
  const json j = parse_json(R"({"a": {"x": 1}, "b": {"x": 2}})", "x.json");
  EXPECT_EQ(j["b"]["x"], 2);
}

// A valid file is loaded.
TEST(LoadJsonFileTest, LoadsValidFile) {
  const test::TempDir dir;
  const json j = load_json_file(dir.write("ok.json", R"({"threshold": 2.0})"));
  EXPECT_EQ(j["threshold"], 2.0);
}

// A truncated file names the file, the position and the reason.
TEST(LoadJsonFileTest, ReportsTruncatedFile) {
  const test::TempDir dir;
  const auto file = dir.write("cut.json", "{\"threshold\": 2.0,\n \"settle_time_s\": ");
  const std::string message = thrown_message<ParamError>([&] { load_json_file(file); });
  EXPECT_THAT(message, HasSubstr(file.string() + ": parse error at line 2"));
  EXPECT_THAT(message, HasSubstr("end of input"));
}

// An empty file is a parse error, not an empty document.
TEST(LoadJsonFileTest, ReportsEmptyFile) {
  const test::TempDir dir;
  const auto file = dir.write("empty.json", "");
  EXPECT_THAT(thrown_message<ParamError>([&] { load_json_file(file); }),
              HasSubstr(file.string() + ": parse error at line 1, column 1"));
}

// A missing file is named.
TEST(LoadJsonFileTest, ReportsMissingFile) {
  EXPECT_THAT(thrown_message<ParamError>([] { load_json_file("/nonexistent/apo/x.json"); }),
              HasSubstr("cannot open JSON file '/nonexistent/apo/x.json'"));
}

}  // namespace
}  // namespace apo
