#include "apo/recognizer/render.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

// The recognizer's ray caster gives the simulator's clean depth for every model and pose.
TEST(RenderModel, MatchesTheSimulatorsCleanRangeImage) {
  const Sensor& sensor = paper_workcell().range_sensor;
  for (const std::string id : {"castle", "block", "stick"}) {
    const ObjectModel& model = models().get(id);
    const ModelShape shape(model);
    for (const Pose& X_WO : {make_pose_rpy({0.02, -0.05, 0.05}, 0.3, -0.2, 1.0),
                             make_pose_rpy({-0.15, 0.1, 0.04}, 1.5707963, 0.0, 0.4)}) {
      sensor_sim::Scene scene;
      scene.add("x", model, X_WO);
      const sensor_sim::RangeImageData truth =
          sensor_sim::render_range(scene, sensor, sensor_sim::NoiseParams::none(), 0);
      const ModelView view = render_model(shape, X_WO, sensor.intrinsics, sensor.X_WS);
      int hits = 0;
      int agree = 0;
      for (int v = 0; v < truth.height(); ++v) {
        for (int u = 0; u < truth.width(); ++u) {
          const float z = truth.depth(u, v);
          const float zr = view.depth(u, v);
          if (std::isnan(z) && std::isnan(zr)) {
            continue;
          }
          ++hits;
          agree += (!std::isnan(z) && !std::isnan(zr) && std::abs(z - zr) < 1e-5) ? 1 : 0;
        }
      }
      EXPECT_GT(hits, 300) << id;
      // Only pixels whose ray grazes an edge may differ by rounding.
      EXPECT_GE(agree, hits - hits / 200 - 2) << id;
      EXPECT_NEAR(view.hit_count(), static_cast<double>(truth.return_count()), hits / 200 + 2)
          << id;
    }
  }
}

TEST(RenderModel, NormalsAreTheHitFacesOutwardNormals) {
  const Sensor& sensor = paper_workcell().range_sensor;
  const ModelShape shape(models().get("block"));
  const Pose X_WO = at(0.0, 0.0, 0.02);
  const ModelView view = render_model(shape, X_WO, sensor.intrinsics, sensor.X_WS);
  // Straight below the sensor is the block's hole: no hit at the centre, the top annulus around.
  EXPECT_TRUE(std::isnan(view.depth(320, 240)) || view.depth(320, 240) > 0.77F);
  const int u = 320 + 25;  // 2 cm off axis at 0.76 m: on the top annulus
  ASSERT_TRUE(view.in_window(u, 240));
  EXPECT_NEAR(view.depth(u, 240), 0.76, 1e-5);
  EXPECT_TRUE(view.normal_W[static_cast<std::size_t>(view.at(u, 240))].isApprox(
      Eigen::Vector3f::UnitZ(), 1e-5F));
}

TEST(RenderDepth, ComposesTheNearestObject) {
  const Sensor& sensor = paper_workcell().range_sensor;
  const ModelShape table(models().get("work_table"));
  const ModelShape castle(models().get("castle"));
  std::vector<int> index;
  const std::vector<float> depth =
      render_depth({{&table, Pose::Identity()}, {&castle, at(0, 0, 0.04)}}, sensor.intrinsics,
                   sensor.X_WS, &index);
  EXPECT_EQ(index[240 * 640 + 320], 1);  // the castle's centre merlon
  EXPECT_NEAR(depth[240 * 640 + 320], 0.72, 1e-5);
  EXPECT_EQ(index[10 * 640 + 10], 0);
  EXPECT_NEAR(depth[10 * 640 + 10], 0.8, 1e-5);
}

}  // namespace
}  // namespace apo::recognizer
