// apo-executor's node in-process on a test domain of its own: plans, transitions and world
// models in, execution results out.

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/dds/conversions.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "apo/msg/validate.hpp"
#include "conversions.hpp"
#include "executor_node.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

using namespace std::chrono_literals;
using testing::paper_tasks;
using testing::Task;

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

msg::WorldModel world_msg(WorldModel world, std::uint64_t segment) {
  world.segment_id = segment;
  msg::WorldModel m = dds::to_msg(world);
  m.header().stamp_ns(dds::now_ns());
  m.header().sequence_number(1);
  return m;
}

// The parts of a transition the executor reads (and what the validator requires).
msg::RelationTransition transition_msg(const Task& task, std::uint64_t segment) {
  const relation_classifier::Transition& t = task.transition;
  msg::RelationTransition m;
  m.segment_id(segment);
  m.header().segment_id(segment);
  m.header().frame_id("world");
  m.header().stamp_ns(dds::now_ns());
  m.manipulated_instance_id(t.manipulated_instance_id);
  m.model_id(t.model_id);
  m.X_WO_pre(dds::to_msg(t.X_WO_pre));
  m.X_WO_post(dds::to_msg(t.X_WO_post));
  m.pre_in_scene(t.pre_in_scene);
  for (auto [state, relation] :
       {std::pair{&m.pre(), t.pre.relation}, std::pair{&m.post(), t.post.relation}}) {
    const relation_classifier::Dof dof = relation_classifier::paper_dof(relation);
    state->relation(static_cast<msg::Relation>(relation));
    state->dof().maintaining(static_cast<std::uint8_t>(dof.maintaining));
    state->dof().detaching(static_cast<std::uint8_t>(dof.detaching));
    state->dof().constraining(static_cast<std::uint8_t>(dof.constraining));
  }
  return m;
}

msg::TaskPlan stamped(msg::TaskPlan m, std::uint64_t stamp, std::uint64_t sequence = 1) {
  m.header().stamp_ns(stamp);
  m.header().sequence_number(sequence);
  return m;
}

class ExecutorNodeTest : public ::testing::Test {
 protected:
  ExecutorNodeTest()
      : participant_("executor_node_test", dds::DdsOptions{.domain_id = test_domain()}),
        loop_(&participant_.health()),
        context_(info_, participant_, loop_, nlohmann::json::object(), "(test)"),
        node_(context_, ExecutorConfig{}),
        plans_(participant_, dds::kTaskPlan),
        transitions_(participant_, dds::kRelationTransition),
        worlds_(participant_, dds::kWorldModel),
        results_(participant_, dds::kExecutionResult) {
    loop_.on(results_, [this](msg::ExecutionResult& r) {
      EXPECT_TRUE(msg::validate(r).ok()) << msg::validate(r).error;
      received_[r.segment_id()].push_back(r);
    });
    EXPECT_TRUE(plans_.wait_for_readers(1, 5s));
    EXPECT_TRUE(transitions_.wait_for_readers(1, 5s));
    EXPECT_TRUE(worlds_.wait_for_readers(1, 5s));
  }

  // Dispatches until segment `segment` has `count` results (at most 20 s).
  bool wait_for_results(std::uint64_t segment, std::size_t count = 1) {
    return loop_.run_until([&] { return received_[segment].size() >= count; }, 20s);
  }

  dds::ServiceInfo info_{"executor", "", "test"};
  dds::Participant participant_;
  dds::Loop loop_;
  dds::ServiceContext context_;
  ExecutorNode node_;
  dds::Writer<msg::TaskPlan> plans_;
  dds::Writer<msg::RelationTransition> transitions_;
  dds::Writer<msg::WorldModel> worlds_;
  dds::Reader<msg::ExecutionResult> results_;
  std::map<std::uint64_t, std::vector<msg::ExecutionResult>> received_;
};

TEST_F(ExecutorNodeTest, ExecutesEachSegmentOnceAndKeepsGoingAfterBadInput) {
  // Segment 1: the castle onto the table; its pre world is the workcell's initial scene.
  const Task& castle = paper_tasks()[0];
  transitions_.write(transition_msg(castle, 1));
  plans_.write(stamped(plan_to_msg(castle.plan, 1), 1'700'000'000'000'000'001ULL));
  ASSERT_TRUE(wait_for_results(1));
  {
    const msg::ExecutionResult& r = received_[1].front();
    EXPECT_EQ(r.verdict(), msg::VERDICT_VERIFIED) << r.reason();
    EXPECT_EQ(r.achieved_relation(), msg::RELATION_A);
    EXPECT_EQ(r.manipulated_instance_id(), "castle-1");
    ASSERT_EQ(r.steps().size(), 3u);
    EXPECT_FALSE(r.steps()[2].contacts().empty());
    EXPECT_EQ(r.header().stamp_ns(), 1'700'000'000'000'000'001ULL);
  }

  // Segment 2: a plan that failed is rejected with its reason, at once.
  planner::TaskPlan failed;
  failed.reason = "no chain of task models from S to I";
  plans_.write(stamped(plan_to_msg(failed, 2), 2));
  ASSERT_TRUE(wait_for_results(2));
  EXPECT_EQ(received_[2].front().verdict(), msg::VERDICT_REJECTED);
  EXPECT_EQ(received_[2].front().reason(), "no plan: no chain of task models from S to I");

  // Segment 3: the block onto the castle, with its own pre world. Segment 1's plan again (another
  // sequence number) goes first: it must not give a second result.
  const Task& block = paper_tasks()[1];
  plans_.write(stamped(plan_to_msg(castle.plan, 1), 1'700'000'000'000'000'001ULL, 2));
  worlds_.write(world_msg(block.pre, 3));
  transitions_.write(transition_msg(block, 3));
  plans_.write(stamped(plan_to_msg(block.plan, 3), 3));
  ASSERT_TRUE(wait_for_results(3));
  EXPECT_EQ(received_[3].front().verdict(), msg::VERDICT_VERIFIED) << received_[3].front().reason();
  EXPECT_EQ(received_[1].size(), 1u);

  // Segment 4: steps that do not chain are rejected; nothing runs.
  planner::TaskPlan broken = block.plan;
  broken.steps[2].entry_X_WO.translation().y() += 0.05;
  worlds_.write(world_msg(block.pre, 4));
  transitions_.write(transition_msg(block, 4));
  plans_.write(stamped(plan_to_msg(broken, 4), 4));
  ASSERT_TRUE(wait_for_results(4));
  EXPECT_EQ(received_[4].front().verdict(), msg::VERDICT_REJECTED);
  EXPECT_NE(received_[4].front().reason().find("do not chain"), std::string::npos);
  for (const msg::StepResult& s : received_[4].front().steps()) {
    EXPECT_EQ(s.status(), msg::STEP_NOT_RUN);
  }

  // Segment 5: a non-finite configuration never reaches the core (the reader drops and counts
  // it); segment 6 is still executed.
  const auto dropped_before = participant_.health().snapshot().dropped_invalid;
  msg::TaskPlan nan_plan = plan_to_msg(block.plan, 5);
  nan_plan.steps()[2].goal_X_WO().position().z(std::numeric_limits<double>::quiet_NaN());
  worlds_.write(world_msg(block.pre, 5));
  transitions_.write(transition_msg(block, 5));
  plans_.write(stamped(nan_plan, 5));
  worlds_.write(world_msg(block.pre, 6));
  transitions_.write(transition_msg(block, 6));
  plans_.write(stamped(plan_to_msg(block.plan, 6), 6));
  ASSERT_TRUE(wait_for_results(6));
  EXPECT_TRUE(received_[5].empty());
  EXPECT_EQ(participant_.health().snapshot().dropped_invalid, dropped_before + 1);
  EXPECT_EQ(received_[6].front().verdict(), msg::VERDICT_VERIFIED);
}

// A plan or a transition naming a model the executor does not know is dropped and counted when
// it arrives, with the model named (it could never be simulated); the next segment still runs.
TEST_F(ExecutorNodeTest, AnUnknownModelIsDroppedAndCounted) {
  const Task& castle = paper_tasks()[0];
  const auto dropped_before = participant_.health().snapshot().dropped_invalid;
  planner::TaskPlan dragon = castle.plan;
  dragon.model_id = "dragon";
  transitions_.write(transition_msg(castle, 1));
  plans_.write(stamped(plan_to_msg(dragon, 1), 1));
  ASSERT_TRUE(loop_.run_until(
      [&] { return participant_.health().snapshot().dropped_invalid == dropped_before + 1; }, 10s));
  EXPECT_NE(participant_.health().snapshot().last_error.find(
                "dropped plan of segment 1: unknown model 'dragon' (model_id)"),
            std::string::npos)
      << participant_.health().snapshot().last_error;

  msg::RelationTransition wyvern = transition_msg(castle, 2);
  wyvern.model_id("wyvern");
  transitions_.write(wyvern);
  plans_.write(stamped(plan_to_msg(castle.plan, 2), 2));
  ASSERT_TRUE(loop_.run_until(
      [&] { return participant_.health().snapshot().dropped_invalid == dropped_before + 2; }, 10s));
  EXPECT_NE(participant_.health().snapshot().last_error.find("unknown model 'wyvern'"),
            std::string::npos)
      << participant_.health().snapshot().last_error;

  worlds_.write(world_msg(castle.pre, 3));
  transitions_.write(transition_msg(castle, 3));
  plans_.write(stamped(plan_to_msg(castle.plan, 3), 3));
  ASSERT_TRUE(wait_for_results(3));
  EXPECT_EQ(received_[3].front().verdict(), msg::VERDICT_VERIFIED) << received_[3].front().reason();
  EXPECT_TRUE(received_[1].empty());
  EXPECT_TRUE(received_[2].empty());
}

// The recognizer saw the castle 4 mm too low; the classifier's fine localization put it back on
// the table. The block's simulation is built at the corrected pose, so the block lands where it
// was observed; without the correction it lands 4 mm low.
TEST_F(ExecutorNodeTest, TheSimulationIsBuiltAtTheCorrectedPoses) {
  const Task& block = paper_tasks()[1];
  WorldModel pre = block.pre;
  ASSERT_NE(pre.find("castle-1"), nullptr);
  const Pose X_WC = pre.find("castle-1")->X_WO;
  Pose X_WC_observed = X_WC;
  X_WC_observed.translation().z() -= 0.004;
  pre.find("castle-1")->X_WO = X_WC_observed;

  worlds_.write(world_msg(pre, 1));
  transitions_.write(transition_msg(block, 1));
  plans_.write(stamped(plan_to_msg(block.plan, 1), 1));
  ASSERT_TRUE(wait_for_results(1));
  EXPECT_EQ(received_[1].front().verdict(), msg::VERDICT_FAILED) << received_[1].front().reason();
  EXPECT_NEAR(received_[1].front().position_error_m(), 0.004, 5e-4);

  msg::RelationTransition corrected = transition_msg(block, 2);
  msg::CorrectedObject castle;
  castle.instance_id("castle-1");
  castle.model_id("castle");
  castle.X_WO_observed(dds::to_msg(X_WC_observed));
  castle.X_WO(dds::to_msg(X_WC));
  corrected.world().push_back(castle);
  worlds_.write(world_msg(pre, 2));
  transitions_.write(corrected);
  plans_.write(stamped(plan_to_msg(block.plan, 2), 2));
  ASSERT_TRUE(wait_for_results(2));
  EXPECT_EQ(received_[2].front().verdict(), msg::VERDICT_VERIFIED) << received_[2].front().reason();
  EXPECT_LT(received_[2].front().position_error_m(), 5e-4);
}

// A transition the classifier could not identify: the planner's failed plan is rejected with its
// reason, as every failed plan is.
TEST_F(ExecutorNodeTest, TheFailedPlanOfAFailedTransitionIsRejected) {
  msg::RelationTransition failed = transition_msg(paper_tasks()[0], 1);
  failed.status(msg::TRANSITION_FAILED);
  failed.reason("the contacts admit no consistent configuration");
  failed.path().clear();
  transitions_.write(failed);
  planner::TaskPlan plan;
  plan.manipulated_instance_id = "castle-1";
  plan.failure = planner::PlanFailure::kTransitionFailed;
  plan.reason = "transition failed: the contacts admit no consistent configuration";
  plans_.write(stamped(plan_to_msg(plan, 1), 1));
  ASSERT_TRUE(wait_for_results(1));
  const msg::ExecutionResult& r = received_[1].front();
  EXPECT_EQ(r.verdict(), msg::VERDICT_REJECTED);
  EXPECT_EQ(r.reason(),
            "no plan: transition failed: the contacts admit no consistent configuration");
  EXPECT_TRUE(r.steps().empty());
}

TEST_F(ExecutorNodeTest, WaitsForTheTransition) {
  const Task& stick = paper_tasks()[2];
  worlds_.write(world_msg(stick.pre, 1));
  plans_.write(stamped(plan_to_msg(stick.plan, 1), 1));
  // Nothing is verified without the observation; then it comes.
  EXPECT_FALSE(loop_.run_until([&] { return !received_[1].empty(); }, 300ms));
  transitions_.write(transition_msg(stick, 1));
  ASSERT_TRUE(wait_for_results(1));
  const msg::ExecutionResult& r = received_[1].front();
  EXPECT_EQ(r.verdict(), msg::VERDICT_VERIFIED) << r.reason();
  EXPECT_EQ(r.expected_relation(), msg::RELATION_H);
  EXPECT_EQ(r.achieved_relation(), msg::RELATION_H);
}

}  // namespace
}  // namespace apo::executor
