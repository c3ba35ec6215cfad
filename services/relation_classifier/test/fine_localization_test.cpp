// Fine localization, the operation dependency list and the wrong-relation repair, on the paper's
// objects: poses observed with errors are corrected onto their face contacts.

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/relation_classifier/fine_localization.hpp"
#include "apo/relation_classifier/observation_correction.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT: the scene builders
using Eigen::Vector3d;

constexpr double kDeg = kPi / 180.0;

Pose tilted(const Pose& X, double roll_rad, double pitch_rad, double yaw_rad) {
  Pose out = X;
  out.linear() = rotation_from_rpy(roll_rad, pitch_rad, yaw_rad) * X.linear();
  return out;
}

Pose shifted(const Pose& X, double dx, double dy, double dz) {
  Pose out = X;
  out.translation() += Vector3d(dx, dy, dz);
  return out;
}

const CorrectedObject& corrected(const Transition& t, const std::string& id) {
  for (const CorrectedObject& o : t.world) {
    if (o.instance_id == id) {
      return o;
    }
  }
  throw std::out_of_range("no corrected object " + id);
}

CorrectedTask run(const WorldModel& pre, const WorldModel& post, const CorrectionState& before,
                  const FineLocalizationParams& params = {}) {
  return correct_task(&pre, post, before, shapes(), &workcell(), IdentificationParams{}, params);
}

// The post world `post` with the manipulated object observed at X_WO.
WorldModel observed(WorldModel post, const Pose& X_WO) {
  post.find(*post.manipulated_instance_id)->X_WO = X_WO;
  return post;
}

WorldModel without_manipulated(WorldModel w) {
  std::erase_if(w.objects,
                [&](const ObjectInstance& o) { return o.instance_id == *w.manipulated_instance_id; });
  w.manipulated_instance_id.reset();
  return w;
}

TEST(FineLocalization, ABlockOnTheTableKeepsItsObservedXYAndYaw) {
  const WorldModel truth = world({table(), object("block-1", "block", at(0.1, -0.05, 0.02, 0.3))},
                                 "block-1");
  const Pose X_obs = tilted(shifted(truth.find("block-1")->X_WO, 4e-4, -3e-4, 6e-4), 0.01,
                            -0.012, 0.004);
  const WorldModel post = observed(truth, X_obs);
  const CorrectedTask task = run(without_manipulated(post), post, initial_correction_state(workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  const Pose& X = task.transition.X_WO_post;
  // Constrained: z and the tilt. Maintaining: x, y, yaw as observed.
  EXPECT_NEAR(X.translation().z(), 0.02, 1e-6);
  EXPECT_NEAR((X.linear() * Vector3d::UnitZ()).dot(Vector3d::UnitZ()), 1.0, 1e-10);
  EXPECT_NEAR(X.translation().x(), X_obs.translation().x(), 2e-4);  // the tilt's lever arm only
  EXPECT_NEAR(X.translation().y(), X_obs.translation().y(), 2e-4);
  const double yaw_obs = rpy_from_rotation(X_obs.linear()).z();
  EXPECT_NEAR(rpy_from_rotation(X.linear()).z(), yaw_obs, 1e-4);
  // Observed and corrected side by side.
  const CorrectedObject& block = corrected(task.transition, "block-1");
  EXPECT_TRUE(block.X_WO_observed.isApprox(X_obs));
  EXPECT_TRUE(block.X_WO.isApprox(X));
  EXPECT_EQ(block.placed_in_segment, 1u);
  EXPECT_TRUE(block.depends_on.empty());  // put against the fixed table only
  EXPECT_FALSE(block.contacts.empty());
}

TEST(FineLocalization, AStickInTheHoleIsCentredInTheClearance) {
  const WorldModel truth = stick_into_block();
  // Observed 0.15 mm toward +x and 0.1 mm toward -y, turned 0.3 deg: still within the clearance.
  const Pose X_obs = tilted(shifted(truth.find("stick-1")->X_WO, 1.5e-4, -1e-4, 0), 0, 0,
                            0.3 * kDeg);
  const WorldModel post = observed(truth, X_obs);
  const CorrectedTask task =
      run(without_manipulated(post), post, observed_correction_state(post, &workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kE);
  // Centred in the hole and turned with it; the block, observed as well, took its share.
  const Pose X = corrected(task.transition, "block-1").X_WO.inverse() * task.transition.X_WO_post;
  EXPECT_NEAR(X.translation().x(), 0.0, 1e-6);
  EXPECT_NEAR(X.translation().y(), 0.0, 1e-6);
  EXPECT_NEAR(rpy_from_rotation(X.linear()).z(), 0.0, 1e-5);
  // Along the hole the contacts leave it free: as observed.
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), X_obs.translation().z(), 1e-6);
}

// The paper's Fig. 19-20 layout: the block's hole over the right crenel, the stick through the
// hole onto the crenel floor. The hole and the crenel are held by the same planes; the block was
// observed 0.5 mm off in x, so no stick pose fits both until the block is corrected (the ODL).
TEST(FineLocalization, TheStickThroughTheHoleIntoTheCrenelCorrectsTheBlock) {
  const Pose X_castle_true = at(0, 0, 0.04);
  const Pose X_block_true = at(0.02, 0, 0.10);
  const Pose X_stick_true = at(0.02, 0, 0.11);
  CorrectionState state = initial_correction_state(workcell());

  // Task 1: the castle, observed slightly high and tilted.
  WorldModel post1 = world({table(), object("castle-1", "castle",
                                            tilted(shifted(X_castle_true, 2e-4, -1e-4, 4e-4),
                                                   0.003, 0, 0.002))},
                           "castle-1");
  CorrectedTask t1 = run(without_manipulated(post1), post1, state);
  ASSERT_EQ(t1.transition.status, TransitionStatus::kOk) << t1.transition.reason;
  EXPECT_NEAR(t1.transition.X_WO_post.translation().z(), 0.04, 1e-6);
  state = t1.after;

  // Task 2: the block onto the castle, 0.5 mm off in x (wrong by more than the clearance).
  WorldModel post2 = post1;
  post2.objects.push_back(object("block-1", "block", shifted(X_block_true, 5e-4, 2e-4, 5e-4)));
  post2.manipulated_instance_id = "block-1";
  CorrectedTask t2 = run(post1, post2, state);
  ASSERT_EQ(t2.transition.status, TransitionStatus::kOk) << t2.transition.reason;
  EXPECT_EQ(t2.transition.post.relation, Relation::kA);
  EXPECT_EQ(corrected(t2.transition, "block-1").depends_on, "castle-1");
  state = t2.after;
  const Pose X_block_before = corrected(t2.transition, "block-1").X_WO;

  // Task 3: the stick, observed off the hole's middle.
  WorldModel post3 = post2;
  post3.objects.push_back(object("stick-1", "stick", shifted(X_stick_true, -1e-4, 1e-4, 3e-4)));
  post3.manipulated_instance_id = "stick-1";
  CorrectedTask t3 = run(post2, post3, state);
  ASSERT_EQ(t3.transition.status, TransitionStatus::kOk) << t3.transition.reason;
  EXPECT_EQ(t3.transition.post.relation, Relation::kH);
  const Pose& castle = corrected(t3.transition, "castle-1").X_WO;
  const Pose& block = corrected(t3.transition, "block-1").X_WO;
  const Pose& stick = t3.transition.X_WO_post;
  // The hole lines up with the crenel: the block moved in x relative to the castle; its own
  // contact (on the merlons) holds; the castle stayed.
  const Vector3d hole_in_castle = castle.inverse() * block.translation();
  EXPECT_NEAR(hole_in_castle.x(), 0.02, 2e-6);
  EXPECT_NEAR(hole_in_castle.z(), 0.06, 2e-6);
  EXPECT_GT(std::abs(block.translation().x() - X_block_before.translation().x()), 3e-4);
  // The castle may take a share of the stick's observation along what the table leaves free.
  const Pose& castle_before = corrected(t2.transition, "castle-1").X_WO;
  EXPECT_LT((castle.translation() - castle_before.translation()).norm(), 2e-4);
  EXPECT_NEAR(castle.translation().z(), 0.04, 1e-6);
  // The stick is centred in both and stands on the crenel floor.
  const Vector3d stick_in_castle = castle.inverse() * stick.translation();
  EXPECT_NEAR(stick_in_castle.x(), 0.02, 2e-6);
  EXPECT_NEAR(stick_in_castle.z(), 0.07, 2e-6);
  const Vector3d stick_in_block = block.inverse() * stick.translation();
  EXPECT_NEAR(stick_in_block.y(), 0.0, 2e-6);
  // Nothing observed is lost.
  EXPECT_TRUE(corrected(t3.transition, "block-1")
                  .X_WO_observed.isApprox(post3.find("block-1")->X_WO));
  EXPECT_EQ(t3.after.objects.at("block-1").depends_on, "castle-1");
}

TEST(FineLocalization, AMovedParentCarriesItsDependents) {
  // The block over the left crenel, 0.4 mm off; a cube on the block beside the hole; then a
  // stick through the hole into the crenel: the block is corrected and the cube moves with it.
  CorrectionState state = initial_correction_state(workcell());
  WorldModel w = world({table(), object("castle-1", "castle", at(0, 0, 0.04))}, "castle-1");
  state = run(without_manipulated(w), w, state).after;
  w.objects.push_back(object("cube-1", "cube", at(0.2, 0.2, 0.02)));  // waiting on the table
  WorldModel w2 = w;
  w2.objects.push_back(object("block-1", "block", at(-0.02 + 4e-4, 0, 0.10)));
  w2.manipulated_instance_id = "block-1";
  CorrectedTask t2 = run(w, w2, state);
  ASSERT_EQ(t2.transition.status, TransitionStatus::kOk) << t2.transition.reason;
  WorldModel w3 = w2;
  w3.find("cube-1")->X_WO = at(-0.02 + 4e-4, 0.035, 0.14);
  w3.manipulated_instance_id = "cube-1";
  CorrectedTask t3 = run(w2, w3, t2.after);
  ASSERT_EQ(t3.transition.status, TransitionStatus::kOk) << t3.transition.reason;
  EXPECT_EQ(corrected(t3.transition, "cube-1").depends_on, "block-1");
  const Pose cube_before = corrected(t3.transition, "cube-1").X_WO;
  WorldModel w4 = w3;
  w4.objects.push_back(object("stick-1", "stick", at(-0.02 + 1e-4, 0, 0.11)));
  w4.manipulated_instance_id = "stick-1";
  const CorrectedTask t4 = run(w3, w4, t3.after);
  ASSERT_EQ(t4.transition.status, TransitionStatus::kOk) << t4.transition.reason;
  const Pose& castle = corrected(t4.transition, "castle-1").X_WO;
  const Pose& block = corrected(t4.transition, "block-1").X_WO;
  const Pose& cube = corrected(t4.transition, "cube-1").X_WO;
  EXPECT_NEAR((castle.inverse() * block).translation().x(), -0.02, 2e-6);
  // Carried: the cube keeps its pose on the block.
  const Pose cube_on_block_before = corrected(t3.transition, "block-1").X_WO.inverse() * cube_before;
  EXPECT_TRUE((block.inverse() * cube).isApprox(cube_on_block_before, 1e-9));
  EXPECT_GT((cube.translation() - cube_before.translation()).norm(), 2e-4);
}

TEST(FineLocalization, AFloatingObjectGetsItsMissedSupport) {
  // Observed 2 mm above the table: beyond the contact tolerance, so no contact at all.
  const WorldModel truth = castle_on_table();
  const WorldModel post = observed(truth, shifted(truth.find("castle-1")->X_WO, 0, 0, 2e-3));
  const CorrectedTask task =
      run(without_manipulated(post), post, initial_correction_state(workcell()));
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  ASSERT_EQ(task.transition.repairs.size(), 1u);
  EXPECT_TRUE(task.transition.repairs[0].added);
  EXPECT_EQ(task.transition.repairs[0].contact.environment_instance_id, "work-table");
  EXPECT_NE(task.transition.repairs[0].reason.find("gravity"), std::string::npos)
      << task.transition.repairs[0].reason;
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), 0.04, 1e-6);
}

TEST(FineLocalization, AContradictingContactIsDropped) {
  // A cube on the table beside a plate leaning 1.2 deg: observed half-way between, both faces
  // look like contacts, but no cube lies flat on both. The plate contact goes: the table
  // supports the cube.
  const double lean = 1.2 * kDeg;
  const WorldModel post = world(
      // The plate's face passes 0.5 mm from the cube's at the cube's mid-height.
      {table(),
       object("plate-1", "plate",
              tilted(at(0, 0.0205 + 0.01 - 0.09 * std::sin(lean), 0.11), lean, 0, 0)),
       object("cube-1", "cube", tilted(at(0, 0, 0.0201), lean / 2, 0, 0))},
      "cube-1");
  CorrectionState state = observed_correction_state(post, &workcell());
  state.objects["plate-1"].fixed = true;
  WorldModel pre = post;
  pre.find("cube-1")->X_WO = at(0.2, 0.2, 0.02);
  pre.manipulated_instance_id.reset();
  const CorrectedTask task = run(pre, post, state);
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  ASSERT_EQ(task.transition.repairs.size(), 1u);
  EXPECT_FALSE(task.transition.repairs[0].added);
  EXPECT_EQ(task.transition.repairs[0].contact.environment_instance_id, "plate-1");
  EXPECT_NE(task.transition.repairs[0].reason.find("contradict"), std::string::npos)
      << task.transition.repairs[0].reason;
  EXPECT_NEAR(task.transition.X_WO_post.translation().z(), 0.02, 1e-6);
}

TEST(FineLocalization, ACorrectionBeyondTheBoundIsAWrongObservation) {
  const WorldModel truth = castle_on_table();
  const WorldModel post = observed(truth, shifted(truth.find("castle-1")->X_WO, 0, 0, 8e-4));
  FineLocalizationParams params;
  params.max_correction_m = 5e-4;
  params.max_repair_changes = 0;
  const CorrectedTask task =
      run(without_manipulated(post), post, initial_correction_state(workcell()), params);
  EXPECT_EQ(task.transition.status, TransitionStatus::kFailed);
  EXPECT_NE(task.transition.reason.find("wrong observation"), std::string::npos)
      << task.transition.reason;
  EXPECT_NE(task.transition.reason.find("castle-1"), std::string::npos);
  // Nothing observed is overwritten: the state keeps the observation.
  EXPECT_TRUE(task.after.objects.at("castle-1").X_WO.isApprox(post.find("castle-1")->X_WO));
}

TEST(FineLocalization, BadProblemsAreNamed) {
  const ShapeLibrary& lib = shapes();
  LocalizationProblem p;
  p.objects.push_back({"a", lib.find("block"), at(0, 0, 0.02), true, 1});
  p.objects.push_back({"b", lib.find("block"), at(0, 0, 0.06), true, 0});
  try {
    localize(p);
    FAIL() << "no error for a cycle";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("dependency cycle a -> b -> a"), std::string::npos)
        << e.what();
  }
  p.objects[0].parent = -1;
  p.objects[1].parent = -1;
  p.contacts.push_back({0, 99, 1, 0});
  EXPECT_THROW(localize(p), std::invalid_argument);
  p.contacts.clear();
  p.objects[0].X_WO.translation().x() = std::nan("");
  EXPECT_THROW(localize(p), std::invalid_argument);
}

TEST(FineLocalization, AContactWithoutOverlapOnlyAlignsTheNormals) {
  const ShapeLibrary& lib = shapes();
  LocalizationProblem p;
  p.objects.push_back({"table", lib.find("work_table"), Pose::Identity(), false, -1});
  // A cube far off the table's edge but "in contact" with its top: only parallel faces follow.
  p.objects.push_back({"cube", lib.find("cube"), tilted(at(3.0, 0, 0.05), 0.01, 0, 0), true, -1});
  const int bottom = lib.find("cube")->shape().find_face("bottom");
  const int top = lib.find("work_table")->shape().find_face("top");
  ASSERT_GE(bottom, 0);
  ASSERT_GE(top, 0);
  p.contacts.push_back({1, bottom, 0, top});
  const LocalizationResult r = localize(p);
  EXPECT_TRUE(r.converged);
  EXPECT_NEAR((r.X_WO[1].linear() * Vector3d::UnitZ()).z(), 1.0, 1e-9);
  EXPECT_NEAR(r.X_WO[1].translation().z(), 0.05, 1e-6);  // not pulled onto the plane
}

}  // namespace
}  // namespace apo::relation_classifier

namespace apo::relation_classifier {
namespace {

TEST(FineLocalization, DisabledLeavesTheObservationAsItIs) {
  using namespace testing;  // NOLINT: the scene builders
  const WorldModel truth = castle_on_table();
  WorldModel post = truth;
  post.find("castle-1")->X_WO.translation().z() += 4e-4;
  WorldModel pre = post;
  pre.objects.pop_back();
  pre.manipulated_instance_id.reset();
  FineLocalizationParams params;
  params.enabled = false;
  const CorrectedTask task = correct_task(&pre, post, initial_correction_state(workcell()), shapes(),
                                          &workcell(), IdentificationParams{}, params);
  ASSERT_EQ(task.transition.status, TransitionStatus::kOk) << task.transition.reason;
  EXPECT_EQ(task.transition.post.relation, Relation::kA);
  EXPECT_TRUE(task.transition.X_WO_post.isApprox(post.find("castle-1")->X_WO));
  EXPECT_TRUE(task.transition.repairs.empty());
}

}  // namespace
}  // namespace apo::relation_classifier
