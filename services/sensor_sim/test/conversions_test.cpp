#include "conversions.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "apo/msg/validate.hpp"
#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

TEST(SensorSimConversionsTest, RangeImageRoundTrip) {
  Scene scene;
  scene.add("table", testing::slab_model(), Pose::Identity());
  const RangeImageData image = render_range(scene, testing::down_sensor(), NoiseParams{}, 4);
  msg::RangeImage m;
  to_msg(image, m);
  msg::Header h;
  h.frame_id("sensor");
  h.sequence_number(1);
  m.header(h);
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.intrinsics().width(), 640U);
  EXPECT_EQ(m.intrinsics().fx(), 800.0);
  EXPECT_EQ(m.depth_m().size(), 640U * 480U);
  const RangeImageData back = from_msg(m);
  EXPECT_TRUE(back.X_WS.isApprox(image.X_WS, 1e-12));
  EXPECT_EQ(back.min_depth_m, image.min_depth_m);
  EXPECT_EQ(back.max_depth_m, image.max_depth_m);
  ASSERT_EQ(back.depth_m.size(), image.depth_m.size());
  for (std::size_t i = 0; i < image.depth_m.size(); ++i) {
    ASSERT_TRUE(back.depth_m[i] == image.depth_m[i] ||
                (std::isnan(back.depth_m[i]) && std::isnan(image.depth_m[i])));
    ASSERT_EQ(msg::is_return(m.depth_m()[i], m),
              image.is_return(static_cast<int>(i % 640), static_cast<int>(i / 640)));
  }
}

TEST(SensorSimConversionsTest, PreparedImageIsValid) {
  msg::Image m;
  prepare_image(m, 640, 480);
  msg::Header h;
  h.frame_id("camera");
  h.sequence_number(1);
  m.header(h);
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.step(), 640U);
  EXPECT_EQ(m.data().size(), 640U * 480U);
}

}  // namespace
}  // namespace apo::sensor_sim
