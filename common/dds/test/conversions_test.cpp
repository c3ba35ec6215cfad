#include "apo/dds/conversions.hpp"

#include <gtest/gtest.h>

#include "apo/msg/validate.hpp"

namespace apo::dds {
namespace {

TEST(ConversionsTest, PoseRoundTrip) {
  const Pose X = make_pose_rpy({0.1, -0.2, 0.3}, 0.4, -0.5, 0.6);
  const Pose back = from_msg(to_msg(X));
  EXPECT_TRUE(back.isApprox(X, 1e-12));
  EXPECT_TRUE(msg::validate(to_msg(X)).ok());
}

TEST(ConversionsTest, WorldModelRoundTripIsValid) {
  WorldModel w;
  w.segment_id = 3;
  w.phase = WorldPhase::kPost;
  w.objects.push_back({.instance_id = "work_table-1", .model_id = "work_table"});
  w.objects.push_back({.instance_id = "stick-1",
                       .model_id = "stick",
                       .X_WO = make_pose_rpy({0, 0, 0.07}, 0, 0, 0.2),
                       .fit_rms_m = 0.0003,
                       .fit_inlier_ratio = 0.9,
                       .observed = true});
  w.manipulated_instance_id = "stick-1";
  const msg::WorldModel m = to_msg(w);
  EXPECT_EQ(msg::validate(m).error, "");
  const WorldModel back = from_msg(m);
  EXPECT_EQ(back.segment_id, 3u);
  EXPECT_EQ(back.phase, WorldPhase::kPost);
  ASSERT_EQ(back.objects.size(), 2u);
  EXPECT_EQ(back.objects[1].instance_id, "stick-1");
  EXPECT_TRUE(back.objects[1].X_WO.isApprox(w.objects[1].X_WO, 1e-12));
  EXPECT_EQ(back.objects[1].fit_rms_m, 0.0003);
  EXPECT_TRUE(back.objects[1].observed);
  EXPECT_EQ(back.manipulated_instance_id, "stick-1");
}

TEST(ConversionsTest, NoManipulatedObjectIsEmptyString) {
  WorldModel w;
  w.segment_id = 1;
  EXPECT_EQ(to_msg(w).manipulated_instance_id(), "");
  EXPECT_FALSE(from_msg(to_msg(w)).manipulated_instance_id.has_value());
}

}  // namespace
}  // namespace apo::dds
