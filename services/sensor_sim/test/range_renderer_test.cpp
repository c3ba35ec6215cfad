#include "apo/sensor_sim/range_renderer.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include <gtest/gtest.h>

#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

using testing::box_model;
using testing::down_sensor;
using testing::kPi;
using testing::slab_model;

struct Stats {
  double mean = 0.0;
  double stddev = 0.0;
  std::size_t count = 0;
};

Stats depth_stats(const RangeImageData& image) {
  Stats s;
  double sum = 0.0;
  double sum2 = 0.0;
  for (const float z : image.depth_m) {
    if (z >= image.min_depth_m && z <= image.max_depth_m) {
      sum += z;
      sum2 += static_cast<double>(z) * z;
      ++s.count;
    }
  }
  s.mean = sum / static_cast<double>(s.count);
  s.stddev = std::sqrt(std::max(0.0, sum2 / static_cast<double>(s.count) - s.mean * s.mean));
  return s;
}

Scene table_scene() {
  Scene scene;
  scene.add("table", slab_model(), Pose::Identity());
  return scene;
}

// A 10 cm cube on the table at the origin (index 1; the table is 0).
Scene cube_scene() {
  Scene scene = table_scene();
  scene.add("cube", box_model("cube", {-0.05, -0.05, 0.0}, {0.05, 0.05, 0.1}), Pose::Identity());
  return scene;
}

NoiseParams edges_only() {
  NoiseParams p = NoiseParams::none();
  p.edge_band_px = 1;
  return p;
}

// The plain table 0.8 m below the sensor is 0.8 m deep everywhere.
TEST(RangeRendererTest, CleanPlaneAtKnownDepth) {
  const RangeImageData image = render_range(table_scene(), down_sensor(), NoiseParams::none(), 1);
  ASSERT_EQ(image.depth_m.size(), 640U * 480U);
  EXPECT_EQ(image.return_count(), image.depth_m.size());
  for (const float z : image.depth_m) {
    ASSERT_NEAR(z, 0.8, 1e-5);
  }
  EXPECT_EQ(image.label(0, 0), 0);
  EXPECT_EQ(image.label(639, 479), 0);
}

// With the noise model the plane is 0.8 m on average and spreads by sigma_z(0.8) = 1.5 mm plus
// the 1.3 mm disparity step; nearly every pixel returns.
TEST(RangeRendererTest, NoisyPlaneHasTheModelledSpread) {
  const NoiseParams noise;
  const RangeImageData image = render_range(table_scene(), down_sensor(), noise, 7);
  const Stats s = depth_stats(image);
  EXPECT_GT(static_cast<double>(s.count), 0.99 * 640 * 480);
  EXPECT_NEAR(s.mean, 0.8, 5e-4);
  EXPECT_NEAR(noise.axial_sigma_m(0.8, 0.0), 0.0012 + 0.0019 * 0.16, 1e-12);
  EXPECT_GT(s.stddev, 0.0013);
  EXPECT_LT(s.stddev, 0.0019);
}

// Depth-dependent axial noise: the table seen from 1.5 m spreads about twice as much.
TEST(RangeRendererTest, AxialNoiseGrowsWithDepth) {
  NoiseParams noise;
  noise.disparity_step_px = 0.0;  // compare the axial term alone
  const Stats near = depth_stats(render_range(table_scene(), down_sensor(0.8), noise, 3));
  const Stats far = depth_stats(render_range(table_scene(), down_sensor(1.5), noise, 3));
  EXPECT_NEAR(far.mean, 1.5, 1e-3);
  const double expected_ratio = noise.axial_sigma_m(1.5, 0.0) / noise.axial_sigma_m(0.8, 0.0);
  EXPECT_NEAR(far.stddev / near.stddev, expected_ratio, 0.15 * expected_ratio);
}

// Quantized depths lie on the disparity grid f b / z = k / 8.
TEST(RangeRendererTest, DepthsAreQuantizedInDisparity) {
  NoiseParams noise = NoiseParams::none();
  noise.disparity_step_px = 0.125;
  noise.axial_a_m = 0.002;  // move the depths off the grid first
  const RangeImageData image = render_range(table_scene(), down_sensor(), noise, 11);
  const double fb = 800.0 * noise.baseline_m;
  int checked = 0;
  for (std::size_t i = 0; i < image.depth_m.size(); i += 97) {
    const double disparity = fb / image.depth_m[i];
    ASSERT_NEAR(disparity * 8.0, std::round(disparity * 8.0), 1e-3) << image.depth_m[i];
    ++checked;
  }
  EXPECT_GT(checked, 3000);
}

// A plane tilted by 30 degrees about x: the clean depth of every pixel is the exact ray-plane
// intersection.
TEST(RangeRendererTest, TiltedPlaneDepthIsExact) {
  const double tilt = kPi / 6;
  Scene scene;
  scene.add("slab", slab_model(), make_pose_rpy({0, 0, 0}, tilt, 0, 0));
  const Sensor sensor = down_sensor();
  const RangeImageData image = render_range(scene, sensor, NoiseParams::none(), 0);
  const Eigen::Vector3d n = rotation_from_rpy(tilt, 0, 0).col(2);
  const Eigen::Vector3d c = sensor.X_WS.translation();
  for (const auto& [u, v] : {std::pair{0, 0}, {320, 240}, {639, 0}, {100, 400}, {639, 479}}) {
    const Eigen::Vector3d ray_in_sensor((u - 319.5) / 800.0, (v - 239.5) / 800.0, 1.0);
    const Eigen::Vector3d ray_in_world = sensor.X_WS.linear() * ray_in_sensor;
    const double t = -n.dot(c) / n.dot(ray_in_world);
    EXPECT_NEAR(image.depth(u, v), t, 1e-5) << u << ", " << v;
    const auto p_W = image.point_in_world(u, v);
    ASSERT_TRUE(p_W.has_value());
    EXPECT_NEAR(n.dot(*p_W), 0.0, 1e-5);
  }
}

// Surfaces seen beyond max_incidence_rad give no return; at 30 degrees they do. On a plane
// tilted by 80 degrees the incidence varies over the image (the view spans +-16.7 degrees
// vertically): every pixel returns exactly where its ray meets the plane at 75 degrees or less.
TEST(RangeRendererTest, GrazingSurfacesGiveNoReturn) {
  NoiseParams noise = NoiseParams::none();
  noise.max_incidence_rad = 75.0 * kPi / 180.0;
  const double tilt = 80.0 * kPi / 180.0;
  Scene steep;
  steep.add("slab", slab_model(), make_pose_rpy({0, 0, 0}, tilt, 0, 0));
  const Sensor sensor = down_sensor();
  const RangeImageData grazing = render_range(steep, sensor, noise, 0);
  EXPECT_FALSE(grazing.is_return(320, 240));
  const Eigen::Vector3d n = rotation_from_rpy(tilt, 0, 0).col(2);
  const Eigen::Vector3d c = sensor.X_WS.translation();
  int checked = 0;
  for (int v = 0; v < 480; v += 7) {
    for (int u = 0; u < 640; u += 7) {
      const Eigen::Vector3d d =
          sensor.X_WS.linear() * Eigen::Vector3d((u - 319.5) / 800.0, (v - 239.5) / 800.0, 1.0);
      const double t = -n.dot(c) / n.dot(d);
      if (!(t > 0.0) || (c + t * d).norm() > 0.5) {
        continue;  // misses the top face near the origin
      }
      const double theta = std::acos(std::abs(n.dot(d)) / d.norm());
      if (std::abs(theta - noise.max_incidence_rad) < 0.005) {
        continue;
      }
      EXPECT_EQ(grazing.is_return(u, v), theta <= noise.max_incidence_rad) << u << ", " << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
  Scene gentle;
  gentle.add("slab", slab_model(), make_pose_rpy({0, 0, 0}, 30.0 * kPi / 180.0, 0, 0));
  EXPECT_EQ(render_range(gentle, down_sensor(), noise, 0).return_count(), 640U * 480U);
}

// Pixels next to the cube's silhouette (a 10 cm depth jump) are missing; away from it they are
// not, and without the edge model none is.
TEST(RangeRendererTest, MissingPixelsAtDepthEdges) {
  const RangeImageData clean = render_range(cube_scene(), down_sensor(), NoiseParams::none(), 0);
  const RangeImageData edged = render_range(cube_scene(), down_sensor(), edges_only(), 0);
  EXPECT_EQ(clean.return_count(), clean.depth_m.size());
  // The cube's top (z = 0.1) projects to |u - 319.5| <= 0.05 * 800 / 0.7 = 57 px.
  EXPECT_NEAR(clean.depth(320, 240), 0.7, 1e-5);
  EXPECT_EQ(clean.label(320, 240), 1);
  EXPECT_EQ(clean.label(10, 10), 0);
  int jumps = 0;
  for (int u = 1; u < 640; ++u) {
    if (std::abs(clean.depth(u, 240) - clean.depth(u - 1, 240)) > 0.05) {
      ++jumps;
      EXPECT_FALSE(edged.is_return(u, 240)) << u;
      EXPECT_FALSE(edged.is_return(u - 1, 240)) << u;
      EXPECT_TRUE(edged.is_return(u + 3, 240)) << u;
      EXPECT_TRUE(edged.is_return(u - 4, 240)) << u;
    }
  }
  EXPECT_EQ(jumps, 2);
  // A band of 2 also drops the next pixel on each side.
  NoiseParams wide = edges_only();
  wide.edge_band_px = 2;
  EXPECT_LT(render_range(cube_scene(), down_sensor(), wide, 0).return_count(),
            edged.return_count());
}

// Same seed, same image (bit for bit); another seed, another image.
TEST(RangeRendererTest, DeterministicFromSeed) {
  const NoiseParams noise;
  const RangeImageData a = render_range(cube_scene(), down_sensor(), noise, 42);
  const RangeImageData b = render_range(cube_scene(), down_sensor(), noise, 42);
  const RangeImageData c = render_range(cube_scene(), down_sensor(), noise, 43);
  ASSERT_EQ(a.depth_m.size(), b.depth_m.size());
  EXPECT_EQ(std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)), 0);
  EXPECT_NE(std::memcmp(a.depth_m.data(), c.depth_m.data(), a.depth_m.size() * sizeof(float)), 0);
  EXPECT_EQ(a.object_index, c.object_index);  // labels are the clean ray cast
}

// Depths outside the sensor's range are no returns.
TEST(RangeRendererTest, OutOfRangeDepthsAreMissing) {
  Sensor sensor = down_sensor();
  sensor.max_range_m = 0.75;
  const RangeImageData image = render_range(cube_scene(), sensor, NoiseParams::none(), 0);
  EXPECT_TRUE(image.is_return(320, 240));  // cube top at 0.7 m
  EXPECT_FALSE(image.is_return(10, 10));   // table at 0.8 m
  EXPECT_TRUE(std::isnan(image.depth(10, 10)));
  EXPECT_FALSE(image.point_in_sensor(10, 10).has_value());
}

// Objects behind the sensor or far outside its view change nothing.
TEST(RangeRendererTest, ObjectsOutOfViewAreCulled) {
  Scene scene = table_scene();
  scene.add("above", box_model("a", {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}),
            make_pose({0, 0, 1.5}, Eigen::Quaterniond::Identity()));
  scene.add("aside", box_model("b", {-0.1, -0.1, 0}, {0.1, 0.1, 0.1}),
            make_pose({3, 0, 0}, Eigen::Quaterniond::Identity()));
  const RangeImageData image = render_range(scene, down_sensor(), NoiseParams::none(), 0);
  for (const std::int16_t label : image.object_index) {
    ASSERT_EQ(label, 0);
  }
}

TEST(RangeRendererTest, RejectsBadSensor) {
  Sensor sensor = down_sensor();
  sensor.intrinsics.fx = 0.0;
  EXPECT_THROW(render_range(table_scene(), sensor, NoiseParams{}, 0), std::invalid_argument);
  sensor = down_sensor();
  sensor.max_range_m = sensor.min_range_m;
  EXPECT_THROW(render_range(table_scene(), sensor, NoiseParams{}, 0), std::invalid_argument);
}

// A non-convex model without convex parts cannot be rendered; a convex one can.
TEST(RangeRendererTest, ShapesNeedConvexPieces) {
  ObjectModel box = box_model("box", {0, 0, 0}, {1, 1, 1});
  box.convex_parts.clear();
  EXPECT_EQ(make_render_shape(box).pieces.size(), 1U);
  Scene scene;
  EXPECT_EQ(scene.add("a", box, Pose::Identity()), 0);
  EXPECT_THROW(scene.add("a", box, Pose::Identity()), std::invalid_argument);
}

// Lateral noise makes silhouettes ragged: some pixels just outside the clean cube top show the
// cube's depth and some just inside show the table's.
TEST(RangeRendererTest, LateralNoiseShiftsEdges) {
  NoiseParams noise = NoiseParams::none();
  noise.lateral_a_px = 0.8;
  const RangeImageData clean = render_range(cube_scene(), down_sensor(), NoiseParams::none(), 0);
  const RangeImageData noisy = render_range(cube_scene(), down_sensor(), noise, 5);
  int moved = 0;
  for (std::size_t i = 0; i < clean.depth_m.size(); ++i) {
    if (std::abs(clean.depth_m[i] - noisy.depth_m[i]) > 0.05) {
      ++moved;
    }
  }
  EXPECT_GT(moved, 50);
  EXPECT_LT(moved, 2000);  // only around the silhouette (about 460 px long)
}

}  // namespace
}  // namespace apo::sensor_sim
