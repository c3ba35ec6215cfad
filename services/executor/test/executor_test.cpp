// The paper's three tasks (§IV-D, Figs. 18-20) planned by the planner's core and executed in
// Bullet: every step succeeds, the achieved relation is the observed one, the pose is close.

#include "apo/executor/executor.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/planner/task_model.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using planner::MotionMacro;
using planner::TaskModelKind;
using relation_classifier::to_letter;
using testing::describe;
using testing::paper_tasks;
using testing::Task;

Executor paper_executor() { return Executor(testing::deploy_models(), testing::paper_workcell()); }

std::vector<TaskModelKind> kinds(const planner::TaskPlan& plan) {
  std::vector<TaskModelKind> k;
  for (const auto& s : plan.steps) {
    k.push_back(s.task_model);
  }
  return k;
}

bool began_with(const StepReport& step, const std::string& other, const Eigen::Vector3d& n) {
  return std::any_of(step.contacts.begin(), step.contacts.end(), [&](const ContactEvent& e) {
    return e.began && e.other_instance_id == other && e.normal_W.dot(n) > 0.99;
  });
}

TEST(PaperTasks, ArePlannedAsInThePaper) {
  const auto& tasks = paper_tasks();
  ASSERT_EQ(tasks.size(), 3u);
  for (const Task& t : tasks) {
    ASSERT_TRUE(t.plan.ok()) << t.plan.reason;
  }
  EXPECT_EQ(kinds(tasks[0].plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
  EXPECT_EQ(kinds(tasks[1].plan),
            (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS, TaskModelKind::kSToA}));
  EXPECT_EQ(tasks[2].path_letters(), "SEH");
  EXPECT_EQ(kinds(tasks[2].plan), (std::vector{TaskModelKind::kAToS, TaskModelKind::kSToS,
                                               TaskModelKind::kSToE, TaskModelKind::kEToH}));
  EXPECT_EQ(tasks[2].plan.steps[2].macro, MotionMacro::kInsertInto);
}

TEST(PaperTasks, CastleOnTheTableIsVerified) {
  const Task& t = paper_tasks()[0];
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.achieved.relation, relation_classifier::Relation::kA);
  EXPECT_EQ(r.expected_relation, relation_classifier::Relation::kA);
  EXPECT_LT(r.error.translation_m, 5e-4) << describe(r);
  EXPECT_LT(r.error.rotation_rad, 5e-3);
  ASSERT_EQ(r.steps.size(), 3u);
  for (const StepReport& s : r.steps) {
    EXPECT_EQ(s.status, StepStatus::kSucceeded);
    EXPECT_GT(s.duration_s, 0.0);
  }
  // The detach breaks the contact with the warehouse table; the move-to-contact makes the one
  // with the work table (Fig. 18).
  EXPECT_TRUE(std::any_of(
      r.steps[0].contacts.begin(), r.steps[0].contacts.end(),
      [](const ContactEvent& e) { return !e.began && e.other_instance_id == "warehouse-table"; }))
      << describe(r);
  EXPECT_TRUE(began_with(r.steps[2], "work-table", Eigen::Vector3d::UnitZ())) << describe(r);
  EXPECT_GT(r.simulated_s, 5.0);
}

TEST(PaperTasks, BlockOnTheCastleIsVerified) {
  const Task& t = paper_tasks()[1];
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.achieved.relation, relation_classifier::Relation::kA);
  EXPECT_LT(r.error.translation_m, 5e-4) << describe(r);
  EXPECT_TRUE(began_with(r.steps[2], "castle-1", Eigen::Vector3d::UnitZ())) << describe(r);
}

TEST(PaperTasks, StickIntoTheHoleIsVerified) {
  const Task& t = paper_tasks()[2];
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.achieved.relation, relation_classifier::Relation::kH);
  EXPECT_EQ(r.expected_relation, relation_classifier::Relation::kH);
  EXPECT_LT(r.error.translation_m, 5e-4) << describe(r);
  // The insertion (S-to-E) keeps off the walls (0.2 mm clearance); the move-to-contact (E-to-H)
  // lands on the crenel floor.
  EXPECT_TRUE(began_with(r.steps[3], "castle-1", Eigen::Vector3d::UnitZ())) << describe(r);
}

TEST(PaperTasks, AGoalObservedTiltedIsPlacedFlat) {
  // The recognizer saw the castle 1.5 degrees off (still relation A within the contact
  // tolerances): the plan carries the tilt, the guarded stop touches one edge, and the alignment
  // turns the bottom flat onto the table, so nothing moves at the release.
  const Task t = testing::make_task(initial_world_model(testing::paper_workcell()), "castle-1",
                                    testing::at(0.0, 0.0, 0.04, 0.026, 0.0, 0.0), 1);
  ASSERT_TRUE(t.plan.ok()) << t.plan.reason;
  ASSERT_EQ(t.transition.post.relation, relation_classifier::Relation::kA);
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(r.verified()) << describe(r);
  EXPECT_LT(rotation_angle(r.final_X_WO.linear()), 1e-3);
  EXPECT_NEAR(r.final_X_WO.translation().z(), 0.04, 5e-5);
  EXPECT_NEAR(r.error.rotation_rad, 0.026, 1e-3);
}

TEST(PaperTasks, ExecutionIsDeterministic) {
  const Task& t = paper_tasks()[1];
  const Executor executor = paper_executor();
  const ExecutionReport a = executor.execute(t.plan, t.pre, t.observation());
  const ExecutionReport b = executor.execute(t.plan, t.pre, t.observation());
  EXPECT_TRUE(a.final_X_WO.isApprox(b.final_X_WO, 0.0));
  EXPECT_EQ(a.simulated_s, b.simulated_s);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  for (std::size_t i = 0; i < a.steps.size(); ++i) {
    EXPECT_EQ(a.steps[i].contacts.size(), b.steps[i].contacts.size());
  }
}

TEST(PaperTasks, PostWorldHasTheObjectAtItsFinalPose) {
  const Task& t = paper_tasks()[0];
  const ExecutionReport r = paper_executor().execute(t.plan, t.pre, t.observation());
  ASSERT_TRUE(r.verified()) << describe(r);
  EXPECT_EQ(r.post_world.phase, WorldPhase::kPost);
  ASSERT_NE(r.post_world.find("castle-1"), nullptr);
  EXPECT_TRUE(r.post_world.find("castle-1")->X_WO.isApprox(r.final_X_WO));
  EXPECT_NE(r.post_world.find("work-table"), nullptr);
  EXPECT_NE(r.post_world.find("block-1"), nullptr);
}

}  // namespace
}  // namespace apo::executor
