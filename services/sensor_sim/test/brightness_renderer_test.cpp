#include "apo/sensor_sim/brightness_renderer.hpp"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "apo/sensor_sim/arm.hpp"
#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

using testing::box_model;
using testing::down_sensor;
using testing::kPi;
using testing::slab_model;

// No noise, no drift, no flicker, no jitter: the image is the shading alone.
LightingParams steady_light() {
  LightingParams l;
  l.noise_sigma = 0.0;
  l.drift_amplitude = 0.0;
  l.flicker_amplitude = 0.0;
  l.gain_jitter = 0.0;
  return l;
}

Scene table_scene(double albedo = 0.3) {
  Scene scene;
  scene.add("table", slab_model(albedo), Pose::Identity());
  return scene;
}

std::vector<std::uint8_t> render(BrightnessRenderer& r, const StaticLayer& layer,
                                 const DynamicScene& dynamic, const FrameSpec& spec) {
  std::vector<std::uint8_t> image(std::size_t{640} * 480);
  r.render(layer, dynamic, spec, image.data(), 640);
  return image;
}

double mean(const std::vector<std::uint8_t>& image) {
  double sum = 0.0;
  for (const std::uint8_t g : image) {
    sum += g;
  }
  return sum / static_cast<double>(image.size());
}

// A Lambertian plane: gray = exposure * albedo * (ambient + (1 - ambient) n . l).
TEST(BrightnessRendererTest, LambertianShading) {
  LightingParams light = steady_light();
  light.light_direction_W = {0.0, 0.6, 0.8};
  BrightnessRenderer r(down_sensor(), light);
  const StaticLayer layer = r.render_static(table_scene(0.5));
  const std::vector<std::uint8_t> image = render(r, layer, {}, {});
  const double expected = 240.0 * 0.5 * (0.3 + 0.7 * 0.8);
  EXPECT_EQ(image[0], static_cast<std::uint8_t>(std::floor(expected + 0.5)));
  EXPECT_EQ(image[640 * 240 + 320], image[0]);
  // A plane turned away from the light gets the ambient part only.
  Scene away;
  away.add("slab", slab_model(0.5), make_pose_rpy({0, 0, 0}, 1.2, 0, 0));
  const std::vector<std::uint8_t> dark = render(r, r.render_static(away), {}, {});
  EXPECT_EQ(dark[640 * 240 + 320], static_cast<std::uint8_t>(std::floor(240 * 0.5 * 0.3 + 0.5)));
}

// gain(t) = 1 + drift sin(2 pi t / T) + flicker sin(2 pi f t): at 30 frames/s, 100 Hz flicker
// repeats every third frame.
TEST(BrightnessRendererTest, DriftAndFlicker) {
  LightingParams light = steady_light();
  light.drift_amplitude = 0.05;
  light.drift_period_s = 20.0;
  light.flicker_amplitude = 0.03;
  BrightnessRenderer r(down_sensor(), light);
  const FrameSpec at_5s{.time_s = 5.0};
  EXPECT_NEAR(r.gain(at_5s), 1.0 + 0.05 + 0.03 * std::sin(2 * kPi * 100 * 5.0), 1e-12);
  const double g1 = r.gain({.time_s = 1.0 / 30});
  const double g4 = r.gain({.time_s = 4.0 / 30});
  const double g2 = r.gain({.time_s = 2.0 / 30});
  EXPECT_NEAR(g1 - 0.05 * std::sin(2 * kPi / 600), g4 - 0.05 * std::sin(2 * kPi * 4 / 600), 1e-9);
  EXPECT_GT(std::abs(g1 - g2), 0.03);
  // The image follows the gain.
  const StaticLayer layer = r.render_static(table_scene(0.5));
  EXPECT_NEAR(mean(render(r, layer, {}, {.time_s = 5.0})) / mean(render(r, layer, {}, {})),
              r.gain(at_5s), 0.01);
}

// Sensor noise: two frames of a static scene differ by N(0, 2 sigma^2) per pixel.
TEST(BrightnessRendererTest, SensorNoiseHasItsSigma) {
  LightingParams light = steady_light();
  light.noise_sigma = 2.0;
  BrightnessRenderer r(down_sensor(), light);
  const StaticLayer layer = r.render_static(table_scene());
  const auto a = render(r, layer, {}, {.frame_index = 1, .seed = 9});
  const auto b = render(r, layer, {}, {.frame_index = 2, .seed = 9});
  double sum2 = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - b[i];
    sum2 += d * d;
  }
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(a.size())), 2.0 * std::sqrt(2.0), 0.15);
  EXPECT_EQ(render(r, layer, {}, {.frame_index = 1, .seed = 9}), a);  // reproducible
}

// A capsule above the table shows where it projects; below the table it is hidden; outside the
// view it costs nothing.
TEST(BrightnessRendererTest, CapsulesOverlayTheStaticScene) {
  BrightnessRenderer r(down_sensor(), steady_light());
  const StaticLayer layer = r.render_static(table_scene());
  const std::vector<std::uint8_t> empty = render(r, layer, {}, {});
  DynamicScene arm;
  arm.capsules.push_back(
      {.a_W = {-0.1, 0, 0.3}, .b_W = {0.1, 0, 0.3}, .radius_m = 0.03, .albedo = 0.9});
  const std::vector<std::uint8_t> with = render(r, layer, arm, {});
  EXPECT_GT(with[640 * 240 + 320], empty[640 * 240 + 320] + 50);
  EXPECT_EQ(with[0], empty[0]);
  // The capsule spans 0.26 x 0.06 m at 0.5 m: about 416 x 96 px.
  const int visible = r.count_visible(layer, arm);
  EXPECT_GT(visible, 30000);
  EXPECT_LT(visible, 45000);
  DynamicScene below;
  below.capsules.push_back({.a_W = {-0.1, 0, -0.2}, .b_W = {0.1, 0, -0.2}, .radius_m = 0.03});
  EXPECT_EQ(r.count_visible(layer, below), 0);
  DynamicScene outside;
  outside.capsules.push_back({.a_W = {2, 0, 0.3}, .b_W = {2.2, 0, 0.3}, .radius_m = 0.03});
  EXPECT_EQ(r.count_visible(layer, outside), 0);
  EXPECT_EQ(render(r, layer, outside, {}), empty);
}

// A carried object is drawn with its albedo where it is nearer than the static scene.
TEST(BrightnessRendererTest, CarriedObjectsOverlayTheStaticScene) {
  BrightnessRenderer r(down_sensor(), steady_light());
  const StaticLayer layer = r.render_static(table_scene(0.3));
  Scene carried;
  carried.add("cube", box_model("cube", {-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05}, 0.9),
              make_pose({0, 0, 0.3}, Eigen::Quaterniond::Identity()));
  const DynamicScene dynamic{.capsules = {}, .objects = carried.objects()};
  const auto image = render(r, layer, dynamic, {});
  const auto empty = render(r, layer, {}, {});
  EXPECT_NEAR(image[640 * 240 + 320], empty[640 * 240 + 320] * 3.0, 2.0);
  EXPECT_GT(r.count_visible(layer, dynamic), 10000);
}

// The arm model: the chain reaches the grasp point, the upper arm starts at the (leaning)
// shoulder, and each link has its length.
TEST(BrightnessRendererTest, ArmReachesTheHand) {
  const ArmParams arm;
  const Eigen::Vector3d hand(0.1, 0.0, 0.15);
  const std::vector<Capsule> links = arm_capsules(arm, hand, {0, 0, -1});
  ASSERT_EQ(links.size(), 4U);
  EXPECT_TRUE(links[0].a_W.isApprox(arm.shoulder_m));
  EXPECT_NEAR((links[1].b_W - links[1].a_W).norm(), arm.upper_arm_m, 1e-9);
  EXPECT_NEAR((links[2].b_W - links[2].a_W).norm(), arm.forearm_m, 1e-9);
  EXPECT_TRUE(links[3].a_W.isApprox(hand + Eigen::Vector3d(0, 0, arm.hand_m)));
  EXPECT_LT(links[2].a_W.z(), std::max(links[1].a_W.z(), links[3].a_W.z()) + 1e-9);  // elbow down
  // Out of reach the person leans: the body link is not empty.
  const std::vector<Capsule> far = arm_capsules(arm, {-0.3, 0.2, 0.05}, {0, 0, -1});
  EXPECT_GT((far[0].b_W - far[0].a_W).norm(), 0.1);
  EXPECT_NEAR((far[1].b_W - far[1].a_W).norm(), arm.upper_arm_m, 1e-9);
}

TEST(BrightnessRendererTest, RejectsBadInput) {
  Sensor bad = down_sensor();
  bad.intrinsics.width = 0;
  EXPECT_THROW(BrightnessRenderer(bad, {}), std::invalid_argument);
  BrightnessRenderer r(down_sensor(), {});
  const StaticLayer layer = r.render_static(table_scene());
  std::vector<std::uint8_t> image(std::size_t{640} * 480);
  EXPECT_THROW(r.render(layer, {}, {}, image.data(), 100), std::invalid_argument);
  StaticLayer small;
  small.width = 10;
  small.height = 10;
  EXPECT_THROW(r.render(small, {}, {}, image.data(), 640), std::invalid_argument);
}

}  // namespace
}  // namespace apo::sensor_sim
