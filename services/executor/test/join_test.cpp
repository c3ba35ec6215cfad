// The executor's input join: plan, observation and pre world per segment.

#include "apo/executor/join.hpp"

#include <chrono>

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::executor {
namespace {

using namespace std::chrono_literals;
using Clock = ExecutionJoin::Clock;
using testing::at;

planner::TaskPlan ok_plan(const std::string& id = "castle-1") {
  planner::TaskPlan plan;
  plan.status = planner::PlanStatus::kOk;
  plan.manipulated_instance_id = id;
  plan.model_id = "castle";
  plan.steps.emplace_back();
  return plan;
}

Observation observed(bool pre_in_scene = true) {
  return Observation{.manipulated_instance_id = "castle-1",
                     .relation = relation_classifier::Relation::kA,
                     .X_WO_pre = at(-0.1, 0.0, 0.04),
                     .X_WO_post = at(0.1, 0.0, 0.04),
                     .pre_in_scene = pre_in_scene};
}

WorldModel world(std::uint64_t segment, WorldPhase phase, double castle_x = 0.1) {
  WorldModel w;
  w.segment_id = segment;
  w.phase = phase;
  w.objects.push_back({"work-table", "work_table", Pose::Identity(), 0.0, 1.0, false});
  w.objects.push_back({"castle-1", "castle", at(castle_x, 0.0, 0.04), 0.0, 1.0, true});
  if (phase == WorldPhase::kPost) {
    w.manipulated_instance_id = "castle-1";
  }
  return w;
}

class JoinTest : public ::testing::Test {
 protected:
  WorldModel initial_ = world(1, WorldPhase::kPre, 0.5);
  Clock::time_point t0_ = Clock::now();
  ExecutionJoin join_{initial_, 2s};
};

TEST_F(JoinTest, SegmentOneStartsFromTheInitialScene) {
  join_.add_plan(1, ok_plan(), t0_);
  EXPECT_TRUE(join_.take_ready(t0_).empty());  // no observation yet
  join_.add_observation(1, observed());
  const auto jobs = join_.take_ready(t0_);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "initial scene");
  EXPECT_EQ(jobs[0].pre.find("castle-1")->X_WO.translation().x(), 0.5);
  EXPECT_EQ(jobs[0].pre.segment_id, 1u);
  ASSERT_TRUE(jobs[0].observation.has_value());
  EXPECT_TRUE(join_.take_ready(t0_).empty());  // handed out once
}

TEST_F(JoinTest, ThePreWorldIsTheSegmentsOwnElseThePreviousPost) {
  join_.add_plan(2, ok_plan(), t0_);
  join_.add_observation(2, observed());
  EXPECT_TRUE(join_.take_ready(t0_).empty());
  join_.add_world(world(1, WorldPhase::kPost, 0.3));
  auto jobs = join_.take_ready(t0_);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "post 1");
  EXPECT_EQ(jobs[0].pre.phase, WorldPhase::kPre);
  EXPECT_FALSE(jobs[0].pre.manipulated_instance_id.has_value());
  EXPECT_EQ(jobs[0].pre.segment_id, 2u);
  // Its own pre world replaces it: a new job.
  join_.add_world(world(2, WorldPhase::kPre, 0.2));
  jobs = join_.take_ready(t0_);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "pre 2");
  EXPECT_EQ(jobs[0].pre.find("castle-1")->X_WO.translation().x(), 0.2);
  // The same content again is another version: replaced inputs count as new.
  join_.add_plan(2, ok_plan(), t0_);
  EXPECT_EQ(join_.take_ready(t0_).size(), 1u);
}

TEST_F(JoinTest, WithoutAPreWorldThePostIsRebuiltAfterTheTimeout) {
  join_.add_plan(3, ok_plan(), t0_);
  join_.add_observation(3, observed());
  join_.add_world(world(3, WorldPhase::kPost));
  EXPECT_TRUE(join_.take_ready(t0_ + 1s).empty());
  const auto jobs = join_.take_ready(t0_ + 2s);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "post 3 rebuilt (no pre world arrived)");
  EXPECT_EQ(jobs[0].pre.find("castle-1")->X_WO.translation().x(), -0.1);
  EXPECT_FALSE(jobs[0].pre.manipulated_instance_id.has_value());
}

TEST(RebuiltPreWorld, TakesOutAnObjectFromTheWarehouse) {
  const WorldModel pre = rebuilt_pre_world(world(1, WorldPhase::kPost), observed(false));
  EXPECT_EQ(pre.find("castle-1"), nullptr);
  EXPECT_NE(pre.find("work-table"), nullptr);
  EXPECT_EQ(pre.phase, WorldPhase::kPre);
}

// The observation of a transition whose fine localization moved the table 0.5 mm down and the
// castle's pre pose to x = -0.1.
Observation corrected() {
  Observation o = observed();
  relation_classifier::CorrectedObject table;
  table.instance_id = "work-table";
  table.model_id = "work_table";
  table.X_WO = at(0.0, 0.0, -0.0005);
  relation_classifier::CorrectedObject castle;
  castle.instance_id = "castle-1";
  castle.model_id = "castle";
  castle.X_WO_observed = at(0.1003, 0.0, 0.041);
  castle.X_WO = o.X_WO_post;
  o.world = {table, castle};
  return o;
}

TEST_F(JoinTest, EveryPreWorldHasTheCorrectedPoses) {
  join_.add_plan(1, ok_plan(), t0_);
  join_.add_observation(1, corrected());
  join_.add_plan(2, ok_plan(), t0_);
  join_.add_observation(2, corrected());
  join_.add_world(world(1, WorldPhase::kPost, 0.3));
  join_.add_plan(3, ok_plan(), t0_);
  join_.add_observation(3, corrected());
  join_.add_world(world(3, WorldPhase::kPost));
  const auto jobs = join_.take_ready(t0_ + 2s);
  ASSERT_EQ(jobs.size(), 3u);
  EXPECT_EQ(jobs[0].pre_source, "initial scene");
  EXPECT_EQ(jobs[1].pre_source, "post 1");
  EXPECT_EQ(jobs[2].pre_source, "post 3 rebuilt (no pre world arrived)");
  for (const ExecutionJoin::Job& job : jobs) {
    ASSERT_NE(job.pre.find("work-table"), nullptr) << job.pre_source;
    EXPECT_EQ(job.pre.find("work-table")->X_WO.translation().z(), -0.0005) << job.pre_source;
    // The manipulated object is where it was before the task, not at its corrected post pose.
    ASSERT_NE(job.pre.find("castle-1"), nullptr) << job.pre_source;
    EXPECT_EQ(job.pre.find("castle-1")->X_WO.translation().x(), -0.1) << job.pre_source;
    EXPECT_EQ(job.pre.phase, WorldPhase::kPre);
    ASSERT_TRUE(job.observation.has_value());
    EXPECT_EQ(job.observation->world.size(), 2u);
  }
}

TEST(CorrectedPreWorld, WithoutCorrectionsThePreWorldIsKept) {
  const WorldModel pre = world(2, WorldPhase::kPre, 0.3);
  const WorldModel same = corrected_pre_world(pre, observed());
  ASSERT_EQ(same.objects.size(), pre.objects.size());
  EXPECT_EQ(same.find("castle-1")->X_WO.translation().x(), 0.3);
  EXPECT_TRUE(same.find("work-table")->X_WO.isApprox(Pose::Identity()));
}

TEST_F(JoinTest, AFailedPlanIsHandedOutAtOnce) {
  planner::TaskPlan failed;
  failed.reason = "no chain";
  join_.add_plan(5, failed, t0_);
  const auto jobs = join_.take_ready(t0_);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "none");
  EXPECT_FALSE(jobs[0].observation.has_value());
  // Later inputs change nothing for it.
  join_.add_observation(5, observed());
  join_.add_world(world(5, WorldPhase::kPre));
  EXPECT_TRUE(join_.take_ready(t0_).empty());
}

// The planner's answer to a failed transition is a failed plan like any other: it needs no
// observation (the failed transition's may be empty) and is handed out at once.
TEST_F(JoinTest, TheFailedPlanOfAFailedTransitionIsHandedOutAtOnce) {
  planner::TaskPlan failed;
  failed.failure = planner::PlanFailure::kTransitionFailed;
  failed.reason = "transition failed: no path from S to F";
  join_.add_observation(6, Observation{});
  join_.add_plan(6, failed, t0_);
  const auto jobs = join_.take_ready(t0_);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "none");
  EXPECT_FALSE(jobs[0].observation.has_value());
  EXPECT_EQ(jobs[0].plan.reason, "transition failed: no path from S to F");
}

TEST(ExecutionJoin, ForgetsOldSegments) {
  ExecutionJoin join(world(1, WorldPhase::kPre), 0s, 10);
  join.add_plan(1, ok_plan(), Clock::now());
  join.add_plan(100, ok_plan(), Clock::now());
  join.add_observation(1, observed());
  join.add_observation(100, observed());
  join.add_world(world(99, WorldPhase::kPost));
  const auto jobs = join.take_ready(Clock::now());
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].segment_id, 100u);
}

}  // namespace
}  // namespace apo::executor
