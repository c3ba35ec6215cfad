// Bad input: plans that cannot be executed are REJECTED with a reason, nothing of them runs, and
// the executor carries on with the next plan.

#include <cmath>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "apo/executor/executor.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using testing::describe;
using testing::paper_tasks;
using testing::Task;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const Executor& executor() {
  static const Executor e(testing::deploy_models(), testing::paper_workcell());
  return e;
}

const Task& castle() { return paper_tasks()[0]; }

void expect_rejected(const planner::TaskPlan& plan, const std::string& words,
                     const WorldModel& pre = castle().pre,
                     const std::optional<Observation>& observation = castle().observation()) {
  const ExecutionReport r = executor().execute(plan, pre, observation);
  EXPECT_EQ(r.verdict, Verdict::kRejected) << describe(r);
  EXPECT_NE(r.reason.find(words), std::string::npos) << r.reason;
  EXPECT_EQ(r.simulated_s, 0.0);
  EXPECT_EQ(r.steps.size(), plan.steps.size());
  for (const StepReport& s : r.steps) {
    EXPECT_EQ(s.status, StepStatus::kNotRun);
    EXPECT_TRUE(s.contacts.empty());
  }
  const std::optional<std::string> why = executor().check_plan(plan, pre, observation);
  ASSERT_TRUE(why.has_value());
  EXPECT_EQ(*why, r.reason);
}

TEST(PlanCheck, TheShippedPlansPass) {
  for (const Task& t : paper_tasks()) {
    EXPECT_EQ(executor().check_plan(t.plan, t.pre, t.observation()), std::nullopt);
  }
}

TEST(PlanCheck, AFailedPlanIsRejectedWithItsReason) {
  planner::TaskPlan plan = castle().plan;
  plan.status = planner::PlanStatus::kFailed;
  plan.reason = "no collision-free grasp of castle-1";
  expect_rejected(plan, "no plan: no collision-free grasp of castle-1");
}

TEST(PlanCheck, StepsThatDoNotChainAreRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[2].entry_X_WO.translation().x() += 0.01;
  expect_rejected(plan,
                  "the steps do not chain: step 2 (S-to-A) starts 10.00 mm and 0.00 deg away from "
                  "where step 1 (S-to-S) ends");
}

TEST(PlanCheck, RelationsThatDoNotChainAreRejected) {
  planner::TaskPlan plan = paper_tasks()[2].plan;
  std::swap(plan.steps[2], plan.steps[3]);
  plan.steps[2].index = 2;
  plan.steps[3].index = 3;
  plan.steps[2].entry_X_WO = plan.steps[1].goal_X_WO;
  plan.steps[3].entry_X_WO = plan.steps[2].goal_X_WO;
  const Task& stick = paper_tasks()[2];
  expect_rejected(plan, "step 2 (E-to-H) starts in relation E but step 1 (S-to-S) ends in S",
                  stick.pre, stick.observation());
}

TEST(PlanCheck, AnUnknownGraspIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.grasp.id = "by_the_tower";
  expect_rejected(plan, "unknown grasp 'by_the_tower' of model 'castle' (known: top_center,");
}

TEST(PlanCheck, AGraspUnlikeTheModelsIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.grasp.X_OG.translation().z() += 0.01;
  expect_rejected(plan, "grasp 'top_center' is 10.00 mm and 0.00 deg away from the model's");
}

TEST(PlanCheck, AnUnknownModelIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.model_id = "dragon";
  expect_rejected(plan, "unknown model 'dragon' of castle-1");
}

TEST(PlanCheck, AGraspTheGripperCannotOpenForIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.grasp.opening_m = 0.09;
  expect_rejected(plan, "opens the jaws 0.09 m, beyond the gripper's 0.085 m");
  plan.grasp.opening_m = 0.05;
  expect_rejected(plan, "opens the jaws 0.05 m, but castle-1 is 0.06 m across them");
}

TEST(PlanCheck, NonFiniteConfigurationsAreRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[2].goal_X_WO.translation().z() = kNaN;
  expect_rejected(plan, "step 2 (S-to-A): goal_X_WO is not a finite rigid transform");

  plan = castle().plan;
  plan.steps[1].via_X_WO[1].linear()(0, 0) = std::numeric_limits<double>::infinity();
  expect_rejected(plan, "step 1 (S-to-S): via_X_WO[1] is not a finite rigid transform");

  plan = castle().plan;
  plan.steps[0].approach_direction_W.x() = kNaN;
  expect_rejected(plan, "step 0 (A-to-S): the approach direction is not finite");

  plan = castle().plan;
  plan.steps[2].max_travel_m = std::numeric_limits<double>::infinity();
  expect_rejected(plan, "step 2 (S-to-A): max_travel_m is not a finite non-negative distance");

  plan = castle().plan;
  plan.grasp.X_OG.translation().y() = kNaN;
  expect_rejected(plan, "grasp 'top_center': X_OG is not a finite rigid transform");
}

TEST(PlanCheck, AConfigurationOutsideTheWorkspaceIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[1].via_X_WO[0].translation().z() = 1e6;
  expect_rejected(plan, "step 1 (S-to-S): via_X_WO[0] is 1e+06 m from the world origin");
}

TEST(PlanCheck, ANonRigidConfigurationIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[0].entry_X_WO.linear() *= 2.0;
  expect_rejected(plan, "step 0 (A-to-S): entry_X_WO is not a finite rigid transform");
}

TEST(PlanCheck, AMacroOtherThanTheTaskModelsIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[2].macro = planner::MotionMacro::kInsertInto;
  expect_rejected(plan,
                  "step 2 (S-to-A): the task model's macro is move-to-contact, not "
                  "insert-into");
}

TEST(PlanCheck, AGuardedMacroWithoutDirectionIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[2].approach_direction_W.setZero();
  expect_rejected(plan, "step 2 (S-to-A): move-to-contact needs an approach direction");
  plan.steps[2].approach_direction_W = Eigen::Vector3d(0.0, 0.0, -0.5);
  expect_rejected(plan, "neither zero nor a unit vector");
}

TEST(PlanCheck, AWrongIndexIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps[1].index = 7;
  expect_rejected(plan, "step 1 (S-to-S) has index 7");
}

TEST(PlanCheck, APlanWithoutStepsIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.steps.clear();
  expect_rejected(plan, "the plan has no steps");
}

TEST(PlanCheck, APlanStartingAwayFromTheObjectIsRejected) {
  // The whole plan moved by 2 cm chains, but the object is not where it starts.
  planner::TaskPlan plan = castle().plan;
  for (planner::PlanStep& s : plan.steps) {
    for (Pose* X_WO : {&s.entry_X_WO, &s.approach_X_WO, &s.goal_X_WO}) {
      X_WO->translation().y() += 0.02;
    }
    for (Pose& via : s.via_X_WO) {
      via.translation().y() += 0.02;
    }
  }
  expect_rejected(plan, "step 0 (A-to-S) starts 20.00 mm and 0.00 deg away from where castle-1 is");
}

TEST(PlanCheck, AnObjectOfAnotherModelIsRejected) {
  planner::TaskPlan plan = castle().plan;
  WorldModel pre = castle().pre;
  pre.find("castle-1")->model_id = "block";
  expect_rejected(plan, "castle-1 is a block in the pre world, the plan moves a castle", pre);
}

TEST(PlanCheck, AnObjectOfUnknownPlaceIsRejected) {
  planner::TaskPlan plan = castle().plan;
  plan.manipulated_instance_id = "castle-9";
  Observation observed = castle().observation();
  observed.manipulated_instance_id = "castle-9";
  observed.pre_in_scene = true;
  expect_rejected(plan, "castle-9 is neither in the pre world nor a start object of the workcell",
                  castle().pre, observed);
}

TEST(PlanCheck, AnObservationOfAnotherObjectIsRejected) {
  Observation observed = castle().observation();
  observed.manipulated_instance_id = "block-1";
  expect_rejected(castle().plan, "the plan moves castle-1 but the observed task moved block-1",
                  castle().pre, observed);
}

TEST(PlanCheck, AnInvalidPreWorldIsRejected) {
  WorldModel pre = castle().pre;
  pre.objects.push_back({"dragon-1", "dragon", Pose::Identity(), 0.0, 1.0, false});
  expect_rejected(castle().plan, "the pre world model is invalid", pre);
}

TEST(PlanCheck, TheExecutorCarriesOnAfterARejection) {
  planner::TaskPlan bad = castle().plan;
  bad.steps[2].goal_X_WO.translation().z() = kNaN;
  EXPECT_EQ(executor().execute(bad, castle().pre, castle().observation()).verdict,
            Verdict::kRejected);
  const ExecutionReport r = executor().execute(castle().plan, castle().pre, castle().observation());
  EXPECT_TRUE(r.verified()) << describe(r);
}

TEST(PlanCheck, WithoutAnObservationThePlanItselfIsTheReference) {
  const ExecutionReport r = executor().execute(castle().plan, castle().pre);
  EXPECT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.expected_relation, castle().plan.goal_relation);
}

}  // namespace
}  // namespace apo::executor
