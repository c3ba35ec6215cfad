#include "apo/segmenter/params.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/params.hpp"

namespace apo::segmenter {
namespace {

using ::testing::HasSubstr;

std::string error_of(const nlohmann::json& j) {
  try {
    params_from_json(j, "segmenter.json");
  } catch (const ParamError& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

TEST(SegmenterParamsTest, ReadsEveryKey) {
  const nlohmann::json j = {
      {"motion", {{"downsample", 4}, {"pixel_threshold", 0.1}, {"compensate_gain", false}}},
      {"start_threshold", 0.01},
      {"start_frames", 4},
      {"end_threshold", 0.005},
      {"end_frames", 10},
      {"settle_time_s", 1.0},
      {"initial_settle_s", 2.0},
      {"max_frame_gap", 3}};
  const SegmenterParams p = params_from_json(j, "x");
  EXPECT_EQ(p.motion.downsample, 4);
  EXPECT_EQ(p.motion.pixel_threshold, 0.1);
  EXPECT_FALSE(p.motion.compensate_gain);
  EXPECT_EQ(p.start_threshold, 0.01);
  EXPECT_EQ(p.start_frames, 4);
  EXPECT_EQ(p.end_threshold, 0.005);
  EXPECT_EQ(p.end_frames, 10);
  EXPECT_EQ(p.settle_time_s, 1.0);
  EXPECT_EQ(p.initial_settle_s, 2.0);
  EXPECT_EQ(p.max_frame_gap, 3);
  EXPECT_EQ(params_from_json(nlohmann::json::object(), "x").end_frames,
            SegmenterParams{}.end_frames);
}

TEST(SegmenterParamsTest, RejectsBadKeysAndValues) {
  EXPECT_THAT(error_of({{"treshold", 1}}), HasSubstr("segmenter.json: unknown key \"treshold\""));
  EXPECT_THAT(error_of({{"motion", {{"scale", 2}}}}), HasSubstr("unknown key \"motion.scale\""));
  EXPECT_THAT(error_of({{"end_frames", 2.5}}), HasSubstr("key \"end_frames\": expected integer"));
  EXPECT_THAT(error_of({{"end_threshold", 0.5}}),
              HasSubstr("end_threshold must be in (0, start_threshold]"));
  EXPECT_THAT(error_of({{"motion", {{"downsample", 0}}}}),
              HasSubstr("motion.downsample must be at least 1"));
}

}  // namespace
}  // namespace apo::segmenter
