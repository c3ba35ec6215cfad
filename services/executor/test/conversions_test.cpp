// Conversions between the executor's core types and apo::msg.

#include "conversions.hpp"

#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "apo/executor/executor.hpp"
#include "apo/msg/validate.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using testing::paper_tasks;

TEST(Conversions, APlanSurvivesTheRoundTrip) {
  const planner::TaskPlan& plan = paper_tasks()[2].plan;
  const msg::TaskPlan m = plan_to_msg(plan, 3);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.segment_id(), 3u);
  EXPECT_EQ(m.header().segment_id(), 3u);
  const planner::TaskPlan back = plan_from_msg(m);
  EXPECT_TRUE(back.ok());
  EXPECT_EQ(back.manipulated_instance_id, plan.manipulated_instance_id);
  EXPECT_EQ(back.model_id, plan.model_id);
  EXPECT_EQ(back.goal_relation, plan.goal_relation);
  EXPECT_EQ(back.grasp.id, plan.grasp.id);
  EXPECT_TRUE(back.grasp.X_OG.isApprox(plan.grasp.X_OG, 1e-12));
  EXPECT_EQ(back.grasp.opening_m, plan.grasp.opening_m);
  ASSERT_EQ(back.steps.size(), plan.steps.size());
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    const planner::PlanStep& a = plan.steps[i];
    const planner::PlanStep& b = back.steps[i];
    EXPECT_EQ(b.index, a.index);
    EXPECT_EQ(b.task_model, a.task_model);
    EXPECT_EQ(b.macro, a.macro);
    EXPECT_EQ(b.from_relation, a.from_relation);
    EXPECT_EQ(b.to_relation, a.to_relation);
    EXPECT_TRUE(b.entry_X_WO.isApprox(a.entry_X_WO, 1e-12));
    EXPECT_TRUE(b.approach_X_WO.isApprox(a.approach_X_WO, 1e-12));
    EXPECT_TRUE(b.goal_X_WO.isApprox(a.goal_X_WO, 1e-12));
    EXPECT_TRUE(b.approach_direction_W.isApprox(a.approach_direction_W, 1e-12) ||
                a.approach_direction_W.isZero());
    EXPECT_EQ(b.via_X_WO.size(), a.via_X_WO.size());
    EXPECT_EQ(b.max_travel_m, a.max_travel_m);
  }
  // The executor takes the converted plan as the original.
  const Executor executor(testing::deploy_models(), testing::paper_workcell());
  EXPECT_EQ(executor.check_plan(back, paper_tasks()[2].pre, paper_tasks()[2].observation()),
            std::nullopt);
}

TEST(Conversions, AFailedPlanKeepsItsReason) {
  planner::TaskPlan plan;
  plan.reason = std::string(2000, 'x');
  const msg::TaskPlan m = plan_to_msg(plan, 1);
  EXPECT_EQ(m.status(), msg::PLAN_FAILED);
  EXPECT_EQ(m.reason().size(), msg::Limits::kMaxTextLength);
  EXPECT_TRUE(msg::validate(m).ok());
  EXPECT_FALSE(plan_from_msg(m).ok());
}

// A failed plan's grasp is not validated, so it is not converted either: a zero quaternion there
// made plan_from_msg throw on a valid sample (found by tests/fuzz: fuzz_cdr,
// regressions/cdr/failed-plan-invalid-grasp).
TEST(Conversions, AFailedPlansGraspIsIgnored) {
  msg::TaskPlan m;
  m.segment_id(1);
  m.header().segment_id(1);
  m.header().frame_id("world");
  m.status(msg::PLAN_FAILED);
  m.reason("no grasp fits");
  m.grasp().X_OG().orientation().w(0.0);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_FALSE(plan_from_msg(m).ok());
}

TEST(Conversions, TheObservationIsTheTransitionsPostRelationAndPoses) {
  msg::RelationTransition m;
  m.manipulated_instance_id("stick-1");
  m.post().relation(msg::RELATION_H);
  m.X_WO_pre().position().x(0.86);
  m.X_WO_pre().orientation().w(1.0);
  m.X_WO_post().position().z(0.11);
  m.X_WO_post().orientation().w(1.0);
  m.pre_in_scene(false);
  msg::CorrectedObject block;
  block.instance_id("block-1");
  block.model_id("block");
  block.X_WO_observed().orientation().w(1.0);
  block.X_WO().position().z(0.0195);
  block.X_WO().orientation().w(1.0);
  msg::FaceContact on_table;
  on_table.face(4);
  on_table.other_instance_id("work-table");
  block.contacts().push_back(on_table);
  m.world().push_back(block);
  const Observation o = observation_from_msg(m);
  EXPECT_EQ(o.manipulated_instance_id, "stick-1");
  EXPECT_EQ(o.relation, relation_classifier::Relation::kH);
  EXPECT_EQ(o.X_WO_pre.translation().x(), 0.86);
  EXPECT_EQ(o.X_WO_post.translation().z(), 0.11);
  EXPECT_FALSE(o.pre_in_scene);
  ASSERT_EQ(o.world.size(), 1u);
  EXPECT_EQ(o.world[0].instance_id, "block-1");
  EXPECT_EQ(o.world[0].X_WO.translation().z(), 0.0195);
  EXPECT_EQ(o.world[0].contacts.size(), 1u);
  // It is the classifier's conversion: the same checks.
  m.world()[0].contacts()[0].face(0x80000000u);
  EXPECT_THROW(observation_from_msg(m), std::invalid_argument);
}

TEST(Conversions, ResultsOfExecutionsAreValidMessages) {
  const Executor executor(testing::deploy_models(), testing::paper_workcell());
  const testing::Task& t = paper_tasks()[0];
  const ExecutionReport verified = executor.execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(verified.verified());
  msg::ExecutionResult m = to_msg(verified, 1);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.verdict(), msg::VERDICT_VERIFIED);
  EXPECT_EQ(m.achieved_relation(), msg::RELATION_A);
  EXPECT_EQ(m.expected_relation(), msg::RELATION_A);
  EXPECT_EQ(m.achieved_dof().maintaining(), 2);
  EXPECT_EQ(m.achieved_dof().detaching(), 1);
  EXPECT_EQ(m.achieved_dof().constraining(), 0);
  ASSERT_EQ(m.steps().size(), 3u);
  EXPECT_EQ(m.steps()[2].status(), msg::STEP_SUCCEEDED);
  EXPECT_FALSE(m.steps()[2].contacts().empty());
  EXPECT_EQ(m.steps()[2].contacts()[0].other_instance_id(), "work-table");
  EXPECT_NEAR(m.final_X_WO().position().z(), 0.04, 1e-4);

  planner::TaskPlan bad = t.plan;
  bad.steps[1].goal_X_WO.translation().x() += 1.0;
  const ExecutionReport rejected = executor.execute(bad, t.pre, t.observation());
  m = to_msg(rejected, 2);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.verdict(), msg::VERDICT_REJECTED);
  EXPECT_EQ(m.steps()[0].status(), msg::STEP_NOT_RUN);
  EXPECT_FALSE(m.reason().empty());

  ExecutionReport failed = verified;
  failed.verdict = Verdict::kFailed;
  failed.steps[2].status = StepStatus::kFailed;
  failed.steps[2].reason = std::string(5000, 'y');
  failed.reason = failed.steps[2].reason;
  m = to_msg(failed, 3);
  ASSERT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.verdict(), msg::VERDICT_FAILED);
  EXPECT_EQ(m.steps()[2].status(), msg::STEP_FAILED);
  EXPECT_EQ(m.reason().size(), msg::Limits::kMaxTextLength);
  EXPECT_EQ(m.reason().substr(m.reason().size() - 3), "...");
}

}  // namespace
}  // namespace apo::executor
