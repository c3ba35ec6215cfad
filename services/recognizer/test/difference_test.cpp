#include "apo/recognizer/difference.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

const WorldModel& empty_table() {
  static const WorldModel w = initial_world_model(paper_workcell());
  return w;
}

int count(const ChangeMask& m, std::uint8_t label) {
  int n = 0;
  for (const std::uint8_t l : m.label) {
    n += l == label ? 1 : 0;
  }
  return n;
}

TEST(DepthNoise, GrowsWithDepthAndIncludesQuantization) {
  const DepthNoise noise;
  EXPECT_GT(noise.sigma_m(1.5, 800.0), noise.sigma_m(0.8, 800.0));
  // At 0.8 m: axial 1.2 + 1.9 * 0.16 = 1.504 mm; the quantization step is 0.8^2 * 0.125 /
  // (800 * 0.075) m, uniformly distributed.
  const double axial = 0.0012 + 0.0019 * 0.16;
  const double q = 0.64 * 0.125 / (800.0 * 0.075) / std::sqrt(12.0);
  EXPECT_NEAR(noise.sigma_m(0.8, 800.0), std::hypot(axial, q), 1e-12);
  DepthNoise no_quantization;
  no_quantization.disparity_step_px = 0.0;
  EXPECT_NEAR(no_quantization.sigma_m(0.8, 800.0), axial, 1e-12);
}

TEST(Difference, NoiseAloneChangesNothing) {
  const DepthImage pre = capture(empty_table(), paper_workcell(), 1);
  const DepthImage post = capture(empty_table(), paper_workcell(), 2);
  const DifferenceParams params;
  const ChangeMask mask = change_mask(pre, post, DepthNoise{}, params);
  EXPECT_TRUE(extract_regions(mask, pre, post, DepthNoise{}, params).empty());
}

TEST(Difference, APlacedObjectAppears) {
  const WorldModel post_world = moved(empty_table(), "castle-1", at(0.05, -0.03, 0.04, 0.3));
  const DepthImage pre = capture(empty_table(), paper_workcell(), 1);
  const DepthImage post = capture(post_world, paper_workcell(), 2);
  const DifferenceParams params;
  const ChangeMask mask = change_mask(pre, post, DepthNoise{}, params);
  const std::vector<Region> regions = extract_regions(mask, pre, post, DepthNoise{}, params);
  ASSERT_EQ(regions.size(), 1U);
  const Region& r = regions[0];
  EXPECT_EQ(r.kind, Region::Kind::kAppeared);
  EXPECT_EQ(count(mask, ChangeMask::kVanished), 0);
  // The castle's top-down footprint (10 x 6 cm at about 0.74 m, 800 px focal length): ~5,200
  // pixels; the region misses only the missing band at its depth edges.
  const double expected_px = 0.10 * 0.06 * std::pow(800.0 / 0.74, 2);
  EXPECT_GT(r.area_px, 0.85 * expected_px);
  EXPECT_LT(r.area_px, 1.1 * expected_px);
  ASSERT_EQ(r.points_W.size(), r.normals_W.size());
  ASSERT_EQ(r.points_W.size(), r.pixels.size());
  // The points lie on the castle (inside its box, with noise; the simulator's lateral noise
  // lets a few pixels show a grazing side face with a large depth error), and top faces point
  // up.
  int up = 0;
  int on_top = 0;
  int in_box = 0;
  const Pose X_OW = post_world.find("castle-1")->X_WO.inverse();
  for (std::size_t i = 0; i < r.points_W.size(); ++i) {
    const Eigen::Vector3d p_O = X_OW * r.points_W[i];
    in_box += p_O.cwiseAbs().maxCoeff() < 0.056 ? 1 : 0;
    if (p_O.z() > 0.015) {
      ++on_top;
      up += r.normals_W[i].z() > std::cos(0.2) ? 1 : 0;
    }
  }
  EXPECT_GT(in_box, 0.97 * r.points_W.size());
  EXPECT_GT(up, 0.85 * on_top);  // the windows of points near a face's edge are one-sided
}

TEST(Difference, AnObjectMovedWithinViewLeavesAVanishedRegion) {
  const WorldModel pre_world = moved(empty_table(), "block-1", at(-0.1, 0.05, 0.02));
  const WorldModel post_world = moved(empty_table(), "block-1", at(0.1, -0.05, 0.02, 0.5));
  const DepthImage pre = capture(pre_world, paper_workcell(), 3);
  const DepthImage post = capture(post_world, paper_workcell(), 4);
  const DifferenceParams params;
  const std::vector<Region> regions = extract_regions(change_mask(pre, post, DepthNoise{}, params),
                                                      pre, post, DepthNoise{}, params);
  ASSERT_EQ(regions.size(), 2U);
  EXPECT_EQ(regions[0].kind, Region::Kind::kAppeared);
  EXPECT_EQ(regions[1].kind, Region::Kind::kVanished);
  // The vanished region's points are the pre capture's: the block's old top at z = 0.04.
  double z = 0.0;
  for (const Eigen::Vector3d& p : regions[1].points_W) {
    z += p.z();
    EXPECT_NEAR(p.x(), -0.1, 0.045);  // the top and, seen obliquely, a side face
  }
  EXPECT_NEAR(z / regions[1].points_W.size(), 0.04, 0.003);
}

TEST(Difference, SmallBlobsAreDropped) {
  const DepthImage pre = capture(empty_table(), paper_workcell(), 1);
  DepthImage post = pre;
  // A 5 x 5 pixel bump of 5 cm: a real change, but below min_region_px.
  for (int v = 100; v < 105; ++v) {
    for (int u = 100; u < 105; ++u) {
      post.depth_m[static_cast<std::size_t>(v * post.width() + u)] -= 0.05F;
    }
  }
  DifferenceParams params;
  const ChangeMask mask = change_mask(pre, post, DepthNoise{}, params);
  EXPECT_EQ(count(mask, ChangeMask::kAppeared), 25);
  EXPECT_TRUE(extract_regions(mask, pre, post, DepthNoise{}, params).empty());
  params.min_region_px = 20;
  EXPECT_EQ(extract_regions(mask, pre, post, DepthNoise{}, params).size(), 1U);
}

TEST(CheckCapture, NamesWhatIsWrong) {
  const DepthImage good = capture(empty_table(), paper_workcell(), 1);
  EXPECT_NO_THROW(check_capture(good, "post"));

  DepthImage short_data = good;
  short_data.depth_m.pop_back();
  EXPECT_THROW(
      {
        try {
          check_capture(short_data, "post");
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("307199 depth values for 640 x 480"),
                    std::string::npos)
              << e.what();
          throw;
        }
      },
      InputError);

  DepthImage all_nan = good;
  std::fill(all_nan.depth_m.begin(), all_nan.depth_m.end(),
            std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(check_capture(all_nan, "post"), InputError);

  DepthImage empty;
  EXPECT_THROW(check_capture(empty, "pre"), InputError);

  DepthImage other = good;
  other.X_WS.translation().x() += 0.01;
  EXPECT_THROW(check_same_sensor(good, other), InputError);
  other = good;
  other.intrinsics.fx = 700.0;
  EXPECT_THROW(check_same_sensor(good, other), InputError);
}

}  // namespace
}  // namespace apo::recognizer
