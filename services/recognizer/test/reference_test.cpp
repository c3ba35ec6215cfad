#include "apo/recognizer/reference.hpp"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"

namespace apo::recognizer {
namespace {

using ::testing::HasSubstr;

std::string deploy() {
  const char* source = std::getenv("APO_SOURCE_DIR");
  return std::string(source != nullptr ? source : APO_TEST_SOURCE_DIR) + "/deploy";
}

Reference sample(const ModelLibrary& models) {
  const Workcell workcell = Workcell::load(deploy() + "/workcells/paper.json", models);
  Reference r;
  r.segment_id = 2;
  r.capture_id = 3;
  r.stamp_ns = 123456789;
  r.image.intrinsics.width = 4;
  r.image.intrinsics.height = 3;
  r.image.min_depth_m = 0.2F;
  r.image.max_depth_m = 3.0F;
  r.image.depth_m = {1.0F, 1.5F, std::numeric_limits<float>::quiet_NaN(),
                     2.0F, 0.0F, 1.25F,
                     1.0F, 1.0F, 1.0F,
                     1.0F, 1.0F, 0.5F};
  r.world = initial_world_model(workcell, 2);
  r.world.phase = WorldPhase::kPost;
  return r;
}

TEST(ReferenceTest, RoundTripsThroughAStateFile) {
  const ModelLibrary models = ModelLibrary::load_directory(deploy() + "/models");
  const Reference r = sample(models);
  const StateData bytes =
      parse_state(format_state(reference_to_state(r).state, reference_to_state(r).blob));
  const Reference back = reference_from_state(bytes, models);
  EXPECT_EQ(back.segment_id, 2U);
  EXPECT_EQ(back.capture_id, 3U);
  EXPECT_EQ(back.stamp_ns, 123456789U);
  EXPECT_EQ(back.image.width(), 4);
  ASSERT_EQ(back.image.depth_m.size(), 12U);
  EXPECT_TRUE(std::isnan(back.image.depth_m[2]));
  EXPECT_EQ(back.image.depth_m[11], 0.5F);
  EXPECT_EQ(back.world.objects.size(), r.world.objects.size());
  EXPECT_EQ(back.world.phase, WorldPhase::kPost);
}

TEST(ReferenceTest, BadStatesNameTheProblem) {
  const ModelLibrary models = ModelLibrary::load_directory(deploy() + "/models");
  StateData s = reference_to_state(sample(models));
  s.blob.resize(s.blob.size() - 4);
  EXPECT_THAT([&] { reference_from_state(s, models); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("44 bytes")));
  s = reference_to_state(sample(models));
  s.state["format"] = "other";
  EXPECT_THROW(reference_from_state(s, models), std::runtime_error);
  s = reference_to_state(sample(models));
  s.state["world"]["objects"][0]["model_id"] = "no-such-model";
  EXPECT_THROW(reference_from_state(s, models), std::runtime_error);
  s = reference_to_state(sample(models));
  s.state.erase("capture_id");
  EXPECT_THAT([&] { reference_from_state(s, models); },
              ::testing::ThrowsMessage<std::runtime_error>(HasSubstr("capture_id")));
}

TEST(ReferenceTest, SegmentsUpToTheRestoredOneAreNotRecognizedAgain) {
  EXPECT_TRUE(needs_recognition(0, nullptr));
  EXPECT_TRUE(needs_recognition(1, nullptr));
  Reference r;
  r.segment_id = 2;
  EXPECT_FALSE(needs_recognition(0, &r));
  EXPECT_FALSE(needs_recognition(1, &r));
  EXPECT_FALSE(needs_recognition(2, &r));
  EXPECT_TRUE(needs_recognition(3, &r));
}

}  // namespace
}  // namespace apo::recognizer
