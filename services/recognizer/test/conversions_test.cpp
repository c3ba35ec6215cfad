#include "conversions.hpp"

#include <gtest/gtest.h>

#include "apo/msg/validate.hpp"
#include "range_msg.hpp"
#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

TEST(Conversions, RangeImageToDepthImage) {
  const DepthImage d = capture(initial_world_model(paper_workcell()), paper_workcell(), 3);
  const msg::RangeImage m = range_msg(d, msg::CAPTURE_INITIAL, 0, 7);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  const DepthImage back = from_msg(m);
  EXPECT_EQ(back.intrinsics.width, 640);
  EXPECT_EQ(back.intrinsics.height, 480);
  EXPECT_EQ(back.intrinsics.fx, d.intrinsics.fx);
  EXPECT_EQ(back.intrinsics.cy, d.intrinsics.cy);
  EXPECT_TRUE(back.X_WS.isApprox(d.X_WS, 1e-12));
  EXPECT_EQ(back.min_depth_m, d.min_depth_m);
  EXPECT_EQ(back.max_depth_m, d.max_depth_m);
  ASSERT_EQ(back.depth_m.size(), d.depth_m.size());
  EXPECT_EQ(0,
            std::memcmp(back.depth_m.data(), d.depth_m.data(), d.depth_m.size() * sizeof(float)));
}

TEST(Conversions, WorldModelCarriesTheCaptureId) {
  WorldModel w = initial_world_model(paper_workcell(), 2);
  w.phase = WorldPhase::kPost;
  w.manipulated_instance_id = "castle-1";
  w.find("castle-1")->observed = true;
  w.find("castle-1")->fit_rms_m = 0.001;
  w.find("castle-1")->fit_inlier_ratio = 0.97;
  const msg::WorldModel m = to_msg(w, 42);
  EXPECT_EQ(m.capture_id(), 42U);
  EXPECT_EQ(m.segment_id(), 2U);
  EXPECT_EQ(m.phase(), msg::WORLD_POST);
  EXPECT_EQ(m.manipulated_instance_id(), "castle-1");
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  const WorldModel back = dds::from_msg(m);
  EXPECT_EQ(back.find("castle-1")->fit_inlier_ratio, 0.97);
  EXPECT_TRUE(back.find("castle-1")->observed);
}

}  // namespace
}  // namespace apo::recognizer
