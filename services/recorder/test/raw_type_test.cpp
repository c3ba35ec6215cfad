// The raw CDR type: bytes pass through unchanged; keys are those of the generated type.

#include "raw_type.hpp"

#include <gtest/gtest.h>

#include "apo/msg/testing/samples.hpp"
#include "conversions.hpp"

namespace apo::recorder {
namespace {

using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;

TEST(RawTypeTest, BytesPassThroughUnchanged) {
  RawPubSubType type("apo::msg::Image", generated_type("apo::msg::Image"));
  EXPECT_STREQ(type.getName(), "apo::msg::Image");
  EXPECT_FALSE(type.keyed());
  RawSample in{to_cdr(msg::testing::sample<msg::Image>())};
  SerializedPayload_t payload(type.getSerializedSizeProvider(&in)());
  ASSERT_TRUE(type.serialize(&in, &payload));
  EXPECT_EQ(payload.length, in.bytes.size());
  EXPECT_EQ(payload.encapsulation, CDR_LE);
  void* out = type.createData();
  ASSERT_TRUE(type.deserialize(&payload, out));
  EXPECT_EQ(static_cast<RawSample*>(out)->bytes, in.bytes);
  type.deleteData(out);
  // Too small a buffer, or less than an encapsulation header: refused.
  SerializedPayload_t small(4);
  EXPECT_FALSE(type.serialize(&in, &small));
  RawSample tiny{{0, 1}};
  EXPECT_FALSE(type.serialize(&tiny, &payload));
}

TEST(RawTypeTest, KeysAreTheGeneratedTypesKeys) {
  RawPubSubType raw("apo::msg::WorldModel", generated_type("apo::msg::WorldModel"));
  ASSERT_TRUE(raw.keyed());
  msg::WorldModelPubSubType generated;
  for (const std::uint64_t segment : {1u, 2u, 77u}) {
    for (const msg::WorldPhase phase : {msg::WORLD_PRE, msg::WORLD_POST}) {
      msg::WorldModel m = msg::testing::sample<msg::WorldModel>();
      m.segment_id(segment);
      m.header().segment_id(segment);
      m.phase(phase);
      RawSample sample{to_cdr(m)};
      InstanceHandle_t want;
      InstanceHandle_t got;
      ASSERT_TRUE(generated.getKey(&m, &want, false));
      ASSERT_TRUE(raw.getKey(&sample, &got, false));
      EXPECT_EQ(got, want);
    }
  }
  RawSample garbage{{0, 1, 0, 0, 1}};
  InstanceHandle_t h;
  EXPECT_FALSE(raw.getKey(&garbage, &h, false));
}

TEST(RawTypeTest, UnknownTypesAreKeyless) {
  RawPubSubType raw("other::Type", generated_type("other::Type"));
  EXPECT_FALSE(raw.keyed());
  EXPECT_EQ(generated_type("other::Type"), nullptr);
  EXPECT_NE(generated_type("apo::msg::ServiceStatus"), nullptr);
}

}  // namespace
}  // namespace apo::recorder
