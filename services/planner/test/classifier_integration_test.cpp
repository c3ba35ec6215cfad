// The planner on transitions made by the relation classifier's own task identification
// (identify_transition) from the pre and post world models, instead of by hand.

#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/planner/planner.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using relation_classifier::identify_transition;
using relation_classifier::ShapeLibrary;
using testing::at;
using testing::Scene;
using testing::SceneBuilder;

struct Planned {
  relation_classifier::Transition transition;
  TaskPlan plan;
  std::string letters;
};

Planned plan_from_worlds(const Scene& scene) {
  Planned p;
  p.transition =
      identify_transition(&scene.pre, scene.post, ShapeLibrary(scene.models), &scene.workcell);
  p.plan = plan_task(p.transition, scene.pre, scene.post, scene.models, scene.workcell);
  for (const auto& step : p.transition.path) {
    p.letters += relation_classifier::to_letter(step.relation);
  }
  return p;
}

std::vector<TaskModelKind> kinds(const TaskPlan& plan) {
  std::vector<TaskModelKind> k;
  for (const PlanStep& s : plan.steps) {
    k.push_back(s.task_model);
  }
  return k;
}

void expect_chained(const TaskPlan& plan) {
  for (std::size_t i = 1; i < plan.steps.size(); ++i) {
    EXPECT_LT(pose_error(plan.steps[i].entry_X_WO, plan.steps[i - 1].goal_X_WO).translation_m,
              1e-9);
  }
}

TEST(WithTheClassifier, CastleOnTheTable) {
  const Scene scene =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  const Planned p = plan_from_worlds(scene);
  EXPECT_FALSE(p.transition.pre_in_scene);
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  EXPECT_EQ(kinds(p.plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
}

TEST(WithTheClassifier, StickIntoTheHole) {
  const Scene scene = SceneBuilder()
                          .object("block-2", "block", at(0.1, 0.0, 0.02))
                          .from_warehouse("stick-1", {at(0.1, 0.0, 0.15), at(0.1, 0.0, 0.055)});
  const Planned p = plan_from_worlds(scene);
  EXPECT_EQ(p.letters, "SE");
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  EXPECT_EQ(kinds(p.plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToE}));
  EXPECT_EQ(p.plan.steps.back().macro, MotionMacro::kInsertInto);
}

TEST(WithTheClassifier, BlockIntoACorner) {
  const Scene scene = SceneBuilder()
                          .box("wall-y", {-0.05, -0.05, 0.0}, {0.2, -0.03, 0.02})
                          .box("wall-x", {-0.05, 0.012, 0.0}, {-0.03, 0.2, 0.02})
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.02)});
  const Planned p = plan_from_worlds(scene);
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  ASSERT_GE(p.plan.steps.size(), 3u);
  EXPECT_EQ(p.plan.steps.back().task_model, TaskModelKind::kCToF);
  EXPECT_EQ(p.plan.steps.back().macro, MotionMacro::kMoveToContact);
}

TEST(WithTheClassifier, BlockSlidIntoAWall) {
  const Scene scene =
      SceneBuilder()
          .box("wall", {0.05, -0.1, 0.0}, {0.07, 0.1, 0.02})
          .in_scene("block-2", "block", {at(-0.05, 0.0, 0.02), at(0.02, 0.0, 0.02)});
  const Planned p = plan_from_worlds(scene);
  EXPECT_TRUE(p.transition.pre_in_scene);
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  EXPECT_EQ(p.plan.steps.back().task_model, TaskModelKind::kAToC);
}

TEST(WithTheClassifier, CastlePickedUpAndPutOnTheBlock) {
  const Scene scene =
      SceneBuilder()
          .object("block-2", "block", at(0.1, 0.0, 0.02))
          .in_scene("castle-2", "castle", {at(-0.2, 0.0, 0.04), at(0.1, 0.0, 0.08)});
  const Planned p = plan_from_worlds(scene);
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  EXPECT_EQ(kinds(p.plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
}

TEST(WithTheClassifier, BlockMovedAcrossTheTable) {
  const Scene scene =
      SceneBuilder().in_scene("block-2", "block", {at(-0.2, 0.0, 0.02), at(0.2, 0.1, 0.02)});
  const Planned p = plan_from_worlds(scene);
  ASSERT_TRUE(p.plan.ok()) << p.letters << ": " << p.plan.reason;
  expect_chained(p.plan);
  EXPECT_EQ(kinds(p.plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
}

}  // namespace
}  // namespace apo::planner
