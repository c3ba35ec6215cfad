// The recognizer framework with a test fitter that knows the truth: candidates, identification,
// the world update, and score_pose.

#include "apo/recognizer/recognizer.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

// Proposes the true pose for the true model and, for any other model, the true pose too (the
// recognizer must then reject the wrong model by score_pose). Records what it was asked.
class OracleFitter : public Fitter {
 public:
  OracleFitter(std::string model_id, Pose X_WO) : model_id_(std::move(model_id)), X_WO_(X_WO) {}
  std::string name() const override { return "oracle"; }
  std::optional<FitResult> fit(const Region& region, const ObjectModel& model,
                               const FitContext& context) override {
    asked.push_back(model.id);
    instances.push_back(context.instance_id.value_or(""));
    EXPECT_EQ(region.kind, Region::Kind::kAppeared);
    FitResult r = score_pose(region, model, X_WO_, context);
    return r;
  }
  std::vector<std::string> asked;
  std::vector<std::string> instances;

 private:
  std::string model_id_;
  Pose X_WO_;
};

TEST(Recognizer, IdentifiesAnObjectFromTheWarehouseByFitting) {
  const Workcell& cell = paper_workcell();
  const WorldModel pre_world = initial_world_model(cell);
  const Pose X_true = at(0.03, 0.02, 0.04, 0.4);
  WorldModel post_world = moved(pre_world, "castle-1", X_true);
  const DepthImage pre = capture(pre_world, cell, 10);
  const DepthImage post = capture(post_world, cell, 11);

  OracleFitter fitter("castle", X_true);
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r = recognizer.recognize(1, pre, post, pre_world);
  ASSERT_TRUE(r.post) << r.error;
  // Every movable model was out of view, so each was a candidate and fitted.
  EXPECT_EQ(fitter.asked, (std::vector<std::string>{"castle", "block", "stick"}));
  EXPECT_EQ(fitter.instances, (std::vector<std::string>{"castle-1", "block-1", "stick-1"}));
  ASSERT_EQ(r.fits.size(), 3U);
  EXPECT_GT(r.fits[0].score, r.fits[1].score);
  EXPECT_GT(r.fits[0].score, r.fits[2].score);
  EXPECT_EQ(r.instance_id, "castle-1");
  EXPECT_EQ(r.appeared_regions, 1);
  EXPECT_EQ(r.vanished_regions, 0);

  const WorldModel& w = *r.post;
  EXPECT_EQ(w.segment_id, 1U);
  EXPECT_EQ(w.phase, WorldPhase::kPost);
  EXPECT_EQ(w.manipulated_instance_id, "castle-1");
  EXPECT_TRUE(w.validate(models()).empty());
  ASSERT_EQ(w.objects.size(), pre_world.objects.size());
  for (const ObjectInstance& o : w.objects) {
    if (o.instance_id == "castle-1") {
      EXPECT_TRUE(o.observed);
      EXPECT_LT(symmetric_pose_error(models().get("castle"), X_true, o.X_WO).translation_m, 1e-9);
      EXPECT_GT(o.fit_inlier_ratio, 0.95);
      EXPECT_GT(o.fit_rms_m, 0.0005);  // the noise: about 1.4 mm at 0.75 m
      EXPECT_LT(o.fit_rms_m, 0.0025);
    } else {
      EXPECT_FALSE(o.observed);
      EXPECT_TRUE(o.X_WO.isApprox(pre_world.find(o.instance_id)->X_WO));
    }
  }
}

TEST(Recognizer, AnObjectThatLeftItsPlaceInViewIsTheCandidateOfItsModel) {
  // The kit has three castles on the warehouse table; castle-2 stands on the work table and is
  // moved within view: it, not castle-1 (out of view), is the candidate for the model castle.
  const Workcell& cell = kit_workcell();
  const WorldModel pre_world = moved(initial_world_model(cell), "castle-2", at(-0.1, 0.05, 0.04));
  const Pose X_true = at(0.1, -0.04, 0.04, 1.2);
  const WorldModel post_world = moved(pre_world, "castle-2", X_true);
  OracleFitter fitter("castle", X_true);
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r =
      recognizer.recognize(3, capture(pre_world, cell, 1), capture(post_world, cell, 2), pre_world);
  ASSERT_TRUE(r.post) << r.error;
  EXPECT_EQ(r.vanished_regions, 1);
  ASSERT_FALSE(r.candidates.empty());
  EXPECT_EQ(r.candidates[0].instance_id, "castle-2");
  EXPECT_TRUE(r.candidates[0].left_place);
  EXPECT_EQ(r.instance_id, "castle-2");
  EXPECT_EQ(r.post->manipulated_instance_id, "castle-2");
  EXPECT_TRUE(r.post->find("castle-2")->X_WO.isApprox(X_true, 1e-9));
  EXPECT_TRUE(r.post->find("castle-1")->X_WO.isApprox(pre_world.find("castle-1")->X_WO));
}

TEST(Recognizer, OfIdenticalPartsOutOfViewTheFirstIsTaken) {
  const Workcell& cell = kit_workcell();
  // castle-1 is placed already; the next castle comes from the warehouse: castle-2.
  const WorldModel pre_world = moved(initial_world_model(cell), "castle-1", at(-0.1, 0.0, 0.04));
  const Pose X_true = at(0.1, 0.0, 0.04, 0.0);
  const WorldModel post_world = moved(pre_world, "castle-2", X_true);
  OracleFitter fitter("castle", X_true);
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r =
      recognizer.recognize(2, capture(pre_world, cell, 5), capture(post_world, cell, 6), pre_world);
  ASSERT_TRUE(r.post) << r.error;
  EXPECT_EQ(r.instance_id, "castle-2");
  // castle-1, in view and still in place, is no candidate.
  for (const Candidate& c : r.candidates) {
    EXPECT_NE(c.instance_id, "castle-1");
  }
}

TEST(Recognizer, NothingAppearedIsAnErrorValue) {
  const Workcell& cell = paper_workcell();
  const WorldModel world = initial_world_model(cell);
  OracleFitter fitter("castle", at(0, 0, 0.04));
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r =
      recognizer.recognize(1, capture(world, cell, 1), capture(world, cell, 2), world);
  EXPECT_FALSE(r.post);
  EXPECT_NE(r.error.find("nothing appeared"), std::string::npos) << r.error;
  EXPECT_TRUE(fitter.asked.empty());
}

TEST(Recognizer, APoseNoModelExplainsIsRejected) {
  const Workcell& cell = paper_workcell();
  const WorldModel pre_world = initial_world_model(cell);
  const WorldModel post_world = moved(pre_world, "castle-1", at(0.0, 0.0, 0.04));
  // The fitter proposes a pose 5 cm off: nothing explains the region.
  OracleFitter fitter("castle", at(0.05, 0.05, 0.04));
  Recognizer recognizer(models(), cell, fitter, {});
  const Recognition r =
      recognizer.recognize(1, capture(pre_world, cell, 1), capture(post_world, cell, 2), pre_world);
  EXPECT_FALSE(r.post);
  EXPECT_NE(r.error.find("no candidate model explains"), std::string::npos) << r.error;
}

TEST(Recognizer, BadInputThrowsInputError) {
  const Workcell& cell = paper_workcell();
  const WorldModel world = initial_world_model(cell);
  OracleFitter fitter("castle", at(0, 0, 0.04));
  Recognizer recognizer(models(), cell, fitter, {});
  const DepthImage good = capture(world, cell, 1);
  DepthImage nan = good;
  std::fill(nan.depth_m.begin(), nan.depth_m.end(), std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW(recognizer.recognize(1, good, nan, world), InputError);
  DepthImage small = good;
  small.intrinsics.width = 320;
  small.depth_m.resize(320 * 480);
  EXPECT_THROW(recognizer.recognize(1, good, small, world), InputError);
  WorldModel unknown = world;
  unknown.objects[0].model_id = "teapot";
  EXPECT_THROW(recognizer.recognize(1, good, good, unknown), InputError);
}

TEST(Recognizer, TheInitialCaptureConfirmsTheAPrioriScene) {
  const Workcell& cell = paper_workcell();
  const WorldModel world = initial_world_model(cell);
  OracleFitter fitter("castle", at(0, 0, 0.04));
  Recognizer recognizer(models(), cell, fitter, {});
  EXPECT_TRUE(recognizer.check_initial(capture(world, cell, 1), world).empty());
  // A castle on the work table that the a priori scene does not know of contradicts the table.
  const std::vector<std::string> problems = recognizer.check_initial(
      capture(world, cell, 1), moved(world, "castle-1", at(0.0, 0.0, 0.5)));
  ASSERT_EQ(problems.size(), 1U);
  EXPECT_NE(problems[0].find("castle-1"), std::string::npos) << problems[0];
}

TEST(ScorePose, PrefersTheTruePoseAndTheRightModel) {
  const Workcell& cell = paper_workcell();
  const WorldModel pre_world = initial_world_model(cell);
  const Pose X_true = make_pose_rpy({0.05, -0.02, 0.03}, 1.5707963267948966, 0.0, 0.3);
  const WorldModel post_world = moved(pre_world, "castle-1", X_true);
  const DepthImage pre = capture(pre_world, cell, 7);
  const DepthImage post = capture(post_world, cell, 8);
  const DifferenceParams dp;
  const std::vector<Region> regions =
      extract_regions(change_mask(pre, post, DepthNoise{}, dp), pre, post, DepthNoise{}, dp);
  ASSERT_EQ(regions.size(), 1U);
  FitContext ctx;
  ctx.pre = &pre;
  ctx.post = &post;
  ctx.pre_world = &pre_world;
  const ObjectModel& castle = models().get("castle");
  const FitResult truth = score_pose(regions[0], castle, X_true, ctx);
  EXPECT_GT(truth.score, 0.9);
  EXPECT_GT(truth.inlier_ratio, 0.95);
  const FitResult shifted =
      score_pose(regions[0], castle, Pose(Eigen::Translation3d(0.005, 0, 0)) * X_true, ctx);
  const FitResult turned = score_pose(
      regions[0], castle, X_true * Pose(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY())), ctx);
  EXPECT_LT(shifted.score, truth.score - 0.05);
  EXPECT_LT(turned.score, truth.score - 0.05);
  // The block at the castle's pose explains less.
  EXPECT_LT(score_pose(regions[0], models().get("block"), X_true, ctx).score, truth.score - 0.2);
  EXPECT_THROW(score_pose(regions[0], castle, X_true, FitContext{}), std::invalid_argument);
}

TEST(SymmetricPoseError, IgnoresTheModelsSymmetries) {
  const ObjectModel& block = models().get("block");
  const Pose X = at(0.1, 0.2, 0.02, 0.3);
  const Pose X_turned = X * Pose(Eigen::AngleAxisd(1.5707963267948966, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(symmetric_pose_error(block, X, X_turned).rotation_rad, 0.0, 1e-9);
  const ObjectModel& castle = models().get("castle");
  EXPECT_NEAR(symmetric_pose_error(castle, X, X_turned).rotation_rad, 1.5707963267948966, 1e-9);
}

// A stick fitted upside down (its 180-degree symmetry about x) while it stood upright before
// the task is reported upright, turned only by the small yaw the fit found; an unsymmetric turn
// is kept as it is.
TEST(ClosestEquivalent, TurnsASymmetricObjectAsLittleAsPossible) {
  const ObjectModel& stick = models().get("stick");
  const Pose X_before = make_pose_rpy({0.86, 0.0, 0.05}, 0, 0, 0);
  const double kPi = 3.14159265358979323846;
  const Pose X_flipped = make_pose_rpy({0.02, 0.0, 0.11}, kPi, 0, 0.01);
  const Pose X = closest_equivalent(stick, X_flipped, X_before);
  EXPECT_TRUE(X.translation().isApprox(X_flipped.translation()));
  EXPECT_GT(X.linear().col(2).z(), 0.999);  // the model's +z (its "top") points up again
  EXPECT_NEAR(rotation_angle(X_before.linear().transpose() * X.linear()), 0.01, 1e-9);
  EXPECT_NEAR(symmetric_pose_error(stick, X_flipped, X).rotation_rad, 0.0, 1e-9);

  const ObjectModel& castle = models().get("castle");
  const Pose X_tilted = make_pose_rpy({0.0, 0.0, 0.04}, 0.3, 0, 0);
  EXPECT_TRUE(closest_equivalent(castle, X_tilted, X_before).isApprox(X_tilted));
}

}  // namespace
}  // namespace apo::recognizer
