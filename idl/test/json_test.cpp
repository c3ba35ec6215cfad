#include "apo/msg/json.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "apo/msg/testing/samples.hpp"

namespace apo::msg {
namespace {

using testing::sample;

template <class T>
class JsonRoundTripTest : public ::testing::Test {};
using MessageTypes = ::testing::Types<Image, CaptureRequest, SegmentEvent, WorldModel,
                                      RelationTransition, TaskPlan, ExecutionResult, ServiceStatus>;
TYPED_TEST_SUITE(JsonRoundTripTest, MessageTypes);

// Decoding the encoding gives back the same message (generated types compare member-wise).
TYPED_TEST(JsonRoundTripTest, DecodeOfEncodeIsIdentity) {
  const TypeParam m = sample<TypeParam>();
  EXPECT_TRUE(from_json<TypeParam>(to_json(m)) == m);
}

TEST(JsonTest, RangeImageNanTravelsAsNull) {
  const RangeImage m = sample<RangeImage>();
  const nlohmann::json j = to_json(m);
  EXPECT_TRUE(j["depth_m"][5].is_null());
  const RangeImage back = from_json<RangeImage>(j);
  EXPECT_TRUE(std::isnan(back.depth_m()[5]));
  EXPECT_EQ(back.depth_m()[4], 0.8f);
}

TEST(JsonTest, EnumsUseTheirNames) {
  const nlohmann::json j = to_json(sample<TaskPlan>());
  EXPECT_EQ(j["steps"][2]["task_model"], "S-to-A");
  EXPECT_EQ(j["steps"][2]["macro"], "move-to-contact");
  EXPECT_EQ(j["goal_relation"], "A");
}

TEST(JsonTest, BytesAreBase64) {
  Image m = sample<Image>();
  m.data() = {'M', 'a', 'n'};
  EXPECT_EQ(to_json(m)["data"], "TWFu");
  EXPECT_EQ(base64_decode("TWE="), (std::vector<std::uint8_t>{'M', 'a'}));
  EXPECT_EQ(base64_decode("TQ=="), (std::vector<std::uint8_t>{'M'}));
  EXPECT_THROW(base64_decode("TQ="), JsonError);
  EXPECT_THROW(base64_decode("T!=="), JsonError);
}

TEST(JsonTest, MissingFieldsKeepDefaults) {
  const auto m = from_json<CaptureRequest>(nlohmann::json{{"capture_id", 9}});
  EXPECT_EQ(m.capture_id(), 9u);
  EXPECT_EQ(m.purpose(), CAPTURE_INITIAL);
}

TEST(JsonTest, UnknownKeyIsNamed) {
  try {
    from_json<WorldModel>(
        nlohmann::json::parse(R"({"objects": [{"instance_id": "a", "colour": 1}]})"));
    FAIL() << "accepted an unknown key";
  } catch (const JsonError& e) {
    EXPECT_STREQ(e.what(), "objects[0].colour: unknown key");
  }
}

TEST(JsonTest, WrongTypeIsNamed) {
  try {
    from_json<WorldModel>(
        nlohmann::json::parse(R"({"objects": [{"X_WO": {"position": {"x": "1"}}}]})"));
    FAIL() << "accepted a string for a number";
  } catch (const JsonError& e) {
    EXPECT_STREQ(e.what(), "objects[0].X_WO.position.x: expected number, got string");
  }
}

TEST(JsonTest, UnknownEnumNameIsNamed) {
  try {
    from_json<TaskPlan>(nlohmann::json{{"goal_relation", "Z"}});
    FAIL() << "accepted relation Z";
  } catch (const JsonError& e) {
    EXPECT_STREQ(e.what(),
                 "goal_relation: unknown value 'Z' (one of: S, A, B, C, D, E, F, G, H, I)");
  }
}

TEST(JsonTest, TransitionCarriesStatusCorrectedWorldAndRepairs) {
  const nlohmann::json j = to_json(sample<RelationTransition>());
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["reason"], "");
  ASSERT_EQ(j["world"].size(), 2u);
  EXPECT_EQ(j["world"][1]["depends_on"], "castle-1");
  EXPECT_EQ(j["world"][1]["placed_in_segment"], 2);
  EXPECT_EQ(j["world"][1]["contacts"][0],
            (nlohmann::json{{"face", 1}, {"other_instance_id", "castle-1"}, {"other_face", 0}}));
  EXPECT_EQ(j["world"][1]["X_WO"]["position"]["z"], 0.05);
  EXPECT_FALSE(j["repairs"][0]["added"].get<bool>());
  EXPECT_EQ(j["repairs"][0]["contact"]["environment_face"], 3);
  const auto failed = from_json<RelationTransition>(
      nlohmann::json{{"status", "failed"}, {"reason", "no path from S to F"}});
  EXPECT_EQ(failed.status(), TRANSITION_FAILED);
  EXPECT_EQ(failed.reason(), "no path from S to F");
}

TEST(JsonTest, NegativeUnsignedIsRejected) {
  EXPECT_THROW(from_json<CaptureRequest>(nlohmann::json{{"capture_id", -1}}), JsonError);
}

TEST(JsonTest, AbbreviateShortensLongArraysAndStrings) {
  const nlohmann::json j = abbreviate(to_json(sample<RangeImage>()), 16, 64);
  EXPECT_EQ(j["depth_m"], "<768 elements>");
  EXPECT_EQ(j["intrinsics"]["width"], 32);
}

// A string field is any bytes on the wire or in a recording; printing its JSON must not throw
// (nlohmann's dump() does on invalid UTF-8: `apo bag info --json` died on a topic name, found
// by tests/fuzz: fuzz_mcap, regressions/mcap/info-json-invalid-utf8).
TEST(JsonTest, ToTextReplacesInvalidUtf8) {
  ServiceStatus m = sample<ServiceStatus>();
  m.last_error(std::string("bad \x91 byte"));
  const nlohmann::json j = to_json(m);
  EXPECT_THROW((void)j.dump(), nlohmann::json::type_error);
  const std::string text = to_text(j);
  EXPECT_NE(text.find("\"last_error\":\"bad \xEF\xBF\xBD byte\""), std::string::npos) << text;
  EXPECT_EQ(to_text(nlohmann::json{{"a", 1}}, 2), "{\n  \"a\": 1\n}");
}

}  // namespace
}  // namespace apo::msg
