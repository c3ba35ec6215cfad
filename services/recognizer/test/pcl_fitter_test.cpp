// The face-based PCL fitter on rendered scenes with the simulator's noise model.

#include "apo/recognizer/pcl_fitter.hpp"

#include <cmath>

#include <gtest/gtest.h>

#include "apo/recognizer/recognizer.hpp"
#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

constexpr double kHalfPi = 1.5707963267948966;

struct Placement {
  std::string instance_id;
  Pose X_WO;
};

std::ostream& operator<<(std::ostream& os, const Placement& p) {
  return os << p.instance_id << " at " << p.X_WO.translation().transpose();
}

class PlacementTest : public ::testing::TestWithParam<Placement> {};

// One object from the warehouse onto the empty work table: recognized among all three movable
// models, pose within the benchmark's 95th-percentile bounds (3 mm, 2 degrees).
TEST_P(PlacementTest, RecognizesModelAndPose) {
  const Placement& p = GetParam();
  const Workcell& cell = paper_workcell();
  const WorldModel pre_world = initial_world_model(cell);
  const WorldModel post_world = moved(pre_world, p.instance_id, p.X_WO);
  PclFaceFitter fitter;
  fitter.prepare(models());
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r = recognizer.recognize(1, capture(pre_world, cell, 21),
                                             capture(post_world, cell, 22), pre_world);
  ASSERT_TRUE(r.post) << r.error;
  EXPECT_EQ(r.instance_id, p.instance_id);
  const ObjectModel& model = models().get(post_world.find(p.instance_id)->model_id);
  const PoseError e = symmetric_pose_error(model, p.X_WO, r.fit.X_WO);
  EXPECT_LT(e.translation_m, 0.003);
  EXPECT_LT(e.rotation_rad, 2.0 * M_PI / 180.0);
  EXPECT_GT(r.fit.inlier_ratio, 0.9);
  EXPECT_LT(r.fit.rms_m, 0.003);
}

INSTANTIATE_TEST_SUITE_P(
    Placements, PlacementTest,
    ::testing::Values(
        Placement{"castle-1", at(0.0, 0.0, 0.04)},
        Placement{"castle-1", at(0.12, -0.08, 0.04, 0.7)},
        // Lying on its front face: the crenellated profile faces up.
        Placement{"castle-1", make_pose_rpy({-0.1, 0.05, 0.03}, kHalfPi, 0.0, 2.0)},
        // Upside down, on its merlons. (Standing on an end it shows a plain 6 x 8 cm rectangle
        // from above, the same for either end: that pose is ambiguous for a sensor overhead.)
        Placement{"castle-1", make_pose_rpy({0.05, 0.1, 0.04}, kHalfPi * 2.0, 0.0, -0.4)},
        Placement{"block-1", at(0.02, 0.0, 0.02, 0.2)},
        Placement{"block-1", make_pose_rpy({-0.15, -0.1, 0.03}, kHalfPi, 0.0, 0.9)},
        Placement{"stick-1", make_pose_rpy({0.0, 0.05, 0.0098}, kHalfPi, 0.0, 0.5)},
        Placement{"stick-1", at(0.1, 0.1, 0.05, 0.3)},
        // Off-centre and seen obliquely: side faces visible.
        Placement{"block-1", at(0.22, 0.16, 0.02, 0.6)}));

TEST(PclFaceFitter, ParamsFromJson) {
  ParamReader reader(nlohmann::json{{"max_refined", 2}, {"icp_rotation_epsilon_rad", 1e-5}},
                     "test");
  const PclFitterParams p = read_pcl_fitter_params(reader);
  reader.finish();
  EXPECT_EQ(p.max_refined, 2);
  EXPECT_EQ(p.icp_rotation_epsilon_rad, 1e-5);
  ParamReader bad(nlohmann::json{{"max_refined", 0}}, "test");
  EXPECT_THROW(read_pcl_fitter_params(bad), ParamError);
  ParamReader unknown(nlohmann::json{{"icp_epsilon", 0.1}}, "test");
  read_pcl_fitter_params(unknown);
  EXPECT_THROW(unknown.finish(), ParamError);
}

TEST(PclFaceFitter, ShippedFitterConfigIsComplete) {
  ParamReader reader(
      load_json_file(source_dir() / "services/recognizer/config/recognizer_pcl.json"),
      "recognizer_pcl.json");
  ParamReader f = reader.object("fitter");
  const PclFitterParams p = read_pcl_fitter_params(f);
  const PclFitterParams defaults;
  EXPECT_EQ(p.max_refined, defaults.max_refined);
  EXPECT_EQ(p.icp_translation_epsilon_m, defaults.icp_translation_epsilon_m);
  EXPECT_EQ(p.in_plane_step_rad, defaults.in_plane_step_rad);
  EXPECT_NO_THROW(f.finish());
}

}  // namespace
}  // namespace apo::recognizer
