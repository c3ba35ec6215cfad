// Faulty plans are failures with a reason, never successes: a goal inside another object, an
// approach that collides, an insertion off its axis (into a hole, between the walls of a slot), a
// jam, no contact within the max travel, the gripper hitting the environment, the object moving
// after the release, and results that do not match the observation. Each is a real Bullet run.

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/executor/executor.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using testing::at;
using testing::describe;
using testing::paper_tasks;
using testing::Task;

Executor paper_executor(const ModelLibrary& models = testing::deploy_models()) {
  return Executor(models, testing::paper_workcell());
}

Pose translated(Pose X_WO, const Eigen::Vector3d& t) {
  X_WO.translation() += t;
  return X_WO;
}

// Moves every configuration of the assembly steps (from `first` on) by `t`, and the transport's
// goal and its last via point with them, so the plan still chains.
planner::TaskPlan shifted(planner::TaskPlan plan, std::size_t first, const Eigen::Vector3d& t) {
  planner::PlanStep& transport = plan.steps[first - 1];
  transport.goal_X_WO = translated(transport.goal_X_WO, t);
  transport.approach_X_WO = translated(transport.approach_X_WO, t);
  if (!transport.via_X_WO.empty()) {
    transport.via_X_WO.back() = translated(transport.via_X_WO.back(), t);
  }
  for (std::size_t i = first; i < plan.steps.size(); ++i) {
    planner::PlanStep& s = plan.steps[i];
    s.entry_X_WO = translated(s.entry_X_WO, t);
    s.approach_X_WO = translated(s.approach_X_WO, t);
    s.goal_X_WO = translated(s.goal_X_WO, t);
  }
  return plan;
}

void expect_failed(const ExecutionReport& r, std::size_t step, const std::string& words) {
  EXPECT_EQ(r.verdict, Verdict::kFailed) << describe(r);
  ASSERT_LT(step, r.steps.size());
  EXPECT_EQ(r.steps[step].status, StepStatus::kFailed) << describe(r);
  EXPECT_NE(r.steps[step].reason.find(words), std::string::npos) << describe(r);
  EXPECT_NE(r.reason.find("step " + std::to_string(step)), std::string::npos) << r.reason;
  for (std::size_t i = step + 1; i < r.steps.size(); ++i) {
    EXPECT_EQ(r.steps[i].status, StepStatus::kNotRun);
  }
}

TEST(Faults, GoalInsideTheTableIsAFailure) {
  const Task& t = paper_tasks()[0];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.0, 0.0, -0.01));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "before the goal configuration, which penetrates 'work-table' by 10 mm");
}

TEST(Faults, AGoalInsideTheCastleIsAFailure) {
  // The block set 5 mm into the castle's merlons (and 2 mm aside, so that its corners lie
  // inside the centre merlon rather than on its faces).
  const Task& t = paper_tasks()[1];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.002, 0.002, -0.005));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2,
                "unexpected contact with castle-1 (normal (0.00, 0.00, 1.00)) while moving to "
                "contact");
  EXPECT_NE(r.reason.find("before the goal configuration, which penetrates 'castle-1' by"),
            std::string::npos)
      << r.reason;
  EXPECT_FALSE(r.verified());
}

TEST(Faults, AGoalAboveTheTableIsAFailure) {
  // 2.5 mm up: the table is no face of the goal (contacts are within 1 mm), so touching it is
  // unexpected.
  const Task& t = paper_tasks()[0];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.0, 0.0, 0.0025));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2,
                "unexpected contact with work-table (normal (0.00, 0.00, 1.00)) while moving to "
                "contact, 2.");
  EXPECT_NE(r.reason.find(" mm beyond the goal configuration"), std::string::npos) << r.reason;
}

TEST(Faults, NoContactWithinTheMaxTravelIsAFailure) {
  const Task& t = paper_tasks()[0];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.0, 0.0, 0.03));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "no contact within the max travel of 40.0 mm");
}

TEST(Faults, AnApproachThroughTheCastleIsAFailure) {
  // The block comes at its goal on top of the castle from below the castle's top, diagonally:
  // its side runs into the castle's side, which the goal does not touch.
  const Task& t = paper_tasks()[1];
  planner::TaskPlan plan = t.plan;
  planner::PlanStep& place = plan.steps[2];
  const Eigen::Vector3d offset(-0.12, 0.0, -0.02);
  place.approach_X_WO = translated(place.goal_X_WO, offset);
  place.approach_direction_W = -offset.normalized();
  place.entry_X_WO = translated(place.approach_X_WO, offset.normalized() * 0.01);
  place.max_travel_m = offset.norm() + 0.01;
  planner::PlanStep& transport = plan.steps[1];
  transport.goal_X_WO = transport.approach_X_WO = place.entry_X_WO;
  transport.via_X_WO.back().translation().head<2>() = place.entry_X_WO.translation().head<2>();
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "unexpected contact with castle-1 (normal (-1.00, 0.00, 0.00))");
}

TEST(Faults, AnObstacleInTheWayDownIsAFailure) {
  // The plan was made for a scene without the plate hanging over the goal.
  ModelLibrary models = testing::deploy_models();
  const Task& t = paper_tasks()[0];
  WorldModel pre = t.pre;
  pre.objects.push_back(testing::add_box(models, "plate", {-0.1, -0.1, 0.2}, {0.1, 0.1, 0.21}));
  const ExecutionReport r = paper_executor(models).execute(t.plan, pre, t.observation());
  expect_failed(r, 1, "unexpected contact with plate (normal (0.00, 0.00, 1.00))");
}

TEST(Faults, TheGripperHittingAnObstacleIsAFailure) {
  // A post beside the castle's goal leaves the castle 8 mm of room but not the finger.
  ModelLibrary models = testing::deploy_models();
  const Task& t = paper_tasks()[0];
  WorldModel pre = t.pre;
  pre.objects.push_back(testing::add_box(models, "post", {-0.02, 0.038, 0.0}, {0.02, 0.06, 0.06}));
  const ExecutionReport r = paper_executor(models).execute(t.plan, pre, t.observation());
  expect_failed(r, 2, "the gripper touches post");
}

TEST(Faults, AnInsertionOffTheAxisByMoreThanTheClearanceIsAFailure) {
  // 1 mm sideways; the stick has 0.2 mm on each side.
  const Task& t = paper_tasks()[2];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.001, 0.0, 0.0));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "block-1 (normal (0.00, 0.00, 1.00)) while inserting along the axis");
}

TEST(Faults, AnInsertionOffTheAxisWithinTheClearanceSucceeds) {
  const Task& t = paper_tasks()[2];
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.0001, 0.0, 0.0));
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  EXPECT_TRUE(r.verified()) << describe(r);
  EXPECT_NEAR(r.error.translation_m, 1e-4, 2e-5) << describe(r);
}

// The tasks of a shipped scenario (deploy/scenarios/<name>.json), each from the previous one's
// post world.
std::vector<Task> scenario_tasks(const std::string& name, Workcell& workcell) {
  const sensor_sim::Scenario scenario = sensor_sim::load_scenario(
      std::filesystem::path(testing::source_dir()) / "deploy" / "scenarios" / (name + ".json"));
  workcell = scenario.workcell;
  std::vector<Task> tasks;
  WorldModel world = initial_world_model(workcell);
  std::uint64_t segment = 1;
  for (const sensor_sim::ScenarioTask& task : scenario.tasks) {
    tasks.push_back(
        testing::make_task(world, task.instance_id, task.X_WO_goal, segment++, workcell));
    world = tasks.back().post;
  }
  return tasks;
}

TEST(Faults, AnInsertionBetweenTheWallsOfASlotOffByMoreThanTheClearanceIsAFailure) {
  // The castle goes down into the slot of two blocks 6.04 cm apart (S-to-B, insert-between),
  // 0.2 mm of clearance on each side; its plan moved 1 mm toward block-1 from there on.
  Workcell kit;
  const std::vector<Task> tasks = scenario_tasks("slot", kit);
  const Task& t = tasks.back();
  ASSERT_EQ(t.path_letters(), "SBDG");
  ASSERT_TRUE(t.plan.ok()) << t.plan.reason;
  ASSERT_EQ(t.plan.steps[2].task_model, planner::TaskModelKind::kSToB);
  const Executor executor(testing::deploy_models(), kit);
  ASSERT_TRUE(executor.execute(t.plan, t.pre, t.observation()).verified());
  const planner::TaskPlan plan = shifted(t.plan, 2, Eigen::Vector3d(0.0, 0.001, 0.0));
  const ExecutionReport r = executor.execute(plan, t.pre, t.observation());
  // Its bottom lands on the top edge of block-1's wall.
  expect_failed(r, 2,
                "unexpected contact with block-1 (normal (0.00, 0.00, 1.00)) while inserting "
                "between the faces");
  // Within the clearance it goes in.
  EXPECT_TRUE(
      executor
          .execute(shifted(t.plan, 2, Eigen::Vector3d(0.0, 0.0001, 0.0)), t.pre, t.observation())
          .verified());
}

TEST(Faults, AnInsertionAxisTiltedBeyondTheClearanceIsAFailure) {
  // 2 degrees: the 4 cm hole admits 0.6 degrees.
  const Task& t = paper_tasks()[2];
  planner::TaskPlan plan = t.plan;
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitY()).toRotationMatrix();
  for (std::size_t i = 2; i < plan.steps.size(); ++i) {
    for (Pose* X_WO :
         {&plan.steps[i].entry_X_WO, &plan.steps[i].approach_X_WO, &plan.steps[i].goal_X_WO}) {
      X_WO->linear() = tilt * X_WO->linear();
    }
  }
  plan.steps[1].goal_X_WO = plan.steps[1].approach_X_WO = plan.steps[2].entry_X_WO;
  plan.steps[1].via_X_WO.back().linear() = plan.steps[2].entry_X_WO.linear();
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "inserting along the axis");
}

TEST(Faults, AnInsertionPressedIntoTheFloorJams) {
  // One insert-into step down onto the crenel floor with its goal 0.8 mm inside the floor: the
  // floor is a face of the goal, so the contact is expected, but the progress stalls while the
  // contact force rises.
  const Task& t = paper_tasks()[2];
  planner::TaskPlan plan = t.plan;
  const planner::PlanStep last = plan.steps.back();
  plan.steps.pop_back();
  planner::PlanStep& insert = plan.steps.back();
  insert.goal_X_WO = translated(last.goal_X_WO, Eigen::Vector3d(0.0, 0.0, -0.0008));
  insert.max_travel_m =
      (insert.goal_X_WO.translation() - insert.approach_X_WO.translation()).norm();
  const ExecutionReport r = paper_executor().execute(plan, t.pre, t.observation());
  expect_failed(r, 2, "jammed while inserting along the axis");
  EXPECT_NE(r.steps[2].reason.find("castle-1 (normal (0.00, 0.00, 1.00))"), std::string::npos)
      << describe(r);
}

TEST(Faults, AnObjectThatMovesAfterTheReleaseIsAFailure) {
  // The stick observed halfway down the hole of a block on the table (relation E): released
  // there, it slides 5 mm down onto the table.
  WorldModel pre = initial_world_model(testing::paper_workcell());
  pre.objects.push_back({"block-2", "block", at(0.1, 0.0, 0.02), 0.0, 1.0, true});
  const Task t = testing::make_task(pre, "stick-1", at(0.1, 0.0, 0.055), 1);
  ASSERT_EQ(t.path_letters(), "SE");
  ASSERT_TRUE(t.plan.ok()) << t.plan.reason;
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  expect_failed(r, t.plan.steps.size() - 1, "the object moved 5.0 mm");
}

TEST(Faults, AnotherRelationThanObservedIsAFailure) {
  const Task& t = paper_tasks()[1];
  Observation observed = t.observation();
  observed.relation = relation_classifier::Relation::kB;
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, observed);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_EQ(r.achieved.relation, relation_classifier::Relation::kA);
  EXPECT_NE(r.reason.find("achieved relation A, observed B"), std::string::npos) << r.reason;
}

TEST(Faults, AnotherPoseThanObservedIsAFailure) {
  const Task& t = paper_tasks()[1];
  Observation observed = t.observation();
  observed.X_WO_post = translated(observed.X_WO_post, Eigen::Vector3d(0.005, 0.0, 0.0));
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, observed);
  EXPECT_EQ(r.verdict, Verdict::kFailed);
  EXPECT_NEAR(r.error.translation_m, 0.005, 1e-4);
  EXPECT_NE(r.reason.find("the final position is 5.00 mm from the observed goal"),
            std::string::npos)
      << r.reason;
}

}  // namespace
}  // namespace apo::executor
