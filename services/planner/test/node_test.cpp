// apo-planner's node in-process on a test domain of its own: transitions and world models in,
// plans out.

#include <unistd.h>

#include <chrono>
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
#include "apo/relation_classifier/msg_conversions.hpp"
#include "conversions.hpp"
#include "planner_node.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using namespace std::chrono_literals;
using testing::at;
using testing::Scene;
using testing::SceneBuilder;

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

msg::WorldModel world_msg(WorldModel world, std::uint64_t segment) {
  world.segment_id = segment;
  msg::WorldModel m = dds::to_msg(world);
  m.header().stamp_ns(dds::now_ns());
  m.header().sequence_number(1);
  return m;
}

msg::RelationTransition transition_msg(const Scene& scene, std::uint64_t segment,
                                       std::uint64_t sequence = 1) {
  msg::RelationTransition m = relation_classifier::to_msg(scene.transition, segment);
  m.header().stamp_ns(1'700'000'000'000'000'000ULL + segment);
  m.header().sequence_number(sequence);
  return m;
}

class PlannerNodeTest : public ::testing::Test {
 protected:
  PlannerNodeTest()
      : participant_("planner_node_test", dds::DdsOptions{.domain_id = test_domain()}),
        loop_(&participant_.health()),
        context_(info_, participant_, loop_, nlohmann::json::object(), "(test)"),
        node_(context_, PlannerConfig{}),
        transitions_(participant_, dds::kRelationTransition),
        worlds_(participant_, dds::kWorldModel),
        plans_(participant_, dds::kTaskPlan) {
    loop_.on(plans_, [this](msg::TaskPlan& plan) {
      EXPECT_TRUE(msg::validate(plan).ok()) << msg::validate(plan).error;
      received_[plan.segment_id()].push_back(plan);
    });
    EXPECT_TRUE(transitions_.wait_for_readers(1, 5s));
    EXPECT_TRUE(worlds_.wait_for_readers(1, 5s));
  }

  // Dispatches until segment `segment` has `count` plans (at most 10 s).
  bool wait_for_plans(std::uint64_t segment, std::size_t count = 1) {
    return loop_.run_until([&] { return received_[segment].size() >= count; }, 10s);
  }

  dds::ServiceInfo info_{"planner", "", "test"};
  dds::Participant participant_;
  dds::Loop loop_;
  dds::ServiceContext context_;
  PlannerNode node_;
  dds::Writer<msg::RelationTransition> transitions_;
  dds::Writer<msg::WorldModel> worlds_;
  dds::Reader<msg::TaskPlan> plans_;
  std::map<std::uint64_t, std::vector<msg::TaskPlan>> received_;
};

TEST_F(PlannerNodeTest, PlansEachSegmentOnceAndKeepsGoingAfterBadInput) {
  // Segment 1: the castle onto the table; its pre world is the workcell's initial scene.
  const Scene castle =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  worlds_.write(world_msg(castle.post, 1));
  transitions_.write(transition_msg(castle, 1));
  ASSERT_TRUE(wait_for_plans(1));
  {
    const TaskPlan plan = from_msg(received_[1].front());
    ASSERT_TRUE(plan.ok()) << plan.reason;
    ASSERT_EQ(plan.steps.size(), 3u);
    EXPECT_EQ(plan.steps[2].task_model, TaskModelKind::kSToA);
    EXPECT_EQ(plan.steps[2].macro, MotionMacro::kMoveToContact);
    EXPECT_EQ(plan.grasp.id, "top_center");
    EXPECT_EQ(received_[1].front().header().stamp_ns(), 1'700'000'000'000'000'001ULL);
  }

  // Segment 2: the block onto the castle, its own pre world. The duplicate of segment 1's
  // transition (another sequence number) goes first on the same writer: it must not give a
  // second plan.
  const Scene block = SceneBuilder()
                          .object("castle-2", "castle", at(0.0, 0.0, 0.04))
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.2), at(0.0, 0.0, 0.10)});
  WorldModel pre2 = block.pre;
  worlds_.write(world_msg(pre2, 2));
  worlds_.write(world_msg(block.post, 2));
  transitions_.write(transition_msg(castle, 1, 2));
  transitions_.write(transition_msg(block, 2));
  ASSERT_TRUE(wait_for_plans(2));
  EXPECT_EQ(received_[1].size(), 1u);
  EXPECT_EQ(received_[2].front().status(), msg::PLAN_OK) << received_[2].front().reason();

  // Segment 3: a transition naming an unknown model is dropped and counted at once (it could
  // never join a world model: those are checked against the same library), with the model named.
  auto dropped_before = participant_.health().snapshot().dropped_invalid;
  Scene dragon = castle;
  dragon.transition.model_id = "dragon";
  worlds_.write(world_msg(castle.post, 3));
  transitions_.write(transition_msg(dragon, 3));
  ASSERT_TRUE(loop_.run_until(
      [&] { return participant_.health().snapshot().dropped_invalid == dropped_before + 1; }, 10s));
  EXPECT_NE(participant_.health().snapshot().last_error.find("unknown model 'dragon' (model_id)"),
            std::string::npos)
      << participant_.health().snapshot().last_error;
  // So is one whose corrected world names one.
  msg::RelationTransition wyvern = transition_msg(castle, 6);
  wyvern.world().resize(1);
  wyvern.world()[0].instance_id("castle-1");
  wyvern.world()[0].model_id("wyvern");
  wyvern.world()[0].X_WO_observed(dds::to_msg(at(0.0, 0.0, 0.04)));
  wyvern.world()[0].X_WO(dds::to_msg(at(0.0, 0.0, 0.04)));
  ASSERT_TRUE(msg::validate(wyvern).ok()) << msg::validate(wyvern).error;
  worlds_.write(world_msg(castle.post, 6));
  transitions_.write(wyvern);
  ASSERT_TRUE(loop_.run_until(
      [&] { return participant_.health().snapshot().dropped_invalid == dropped_before + 2; }, 10s));
  EXPECT_NE(participant_.health().snapshot().last_error.find("'wyvern' (world[0].model_id)"),
            std::string::npos)
      << participant_.health().snapshot().last_error;

  // Segment 4: a face index beyond int is dropped and counted; segment 5 is still planned.
  dropped_before = participant_.health().snapshot().dropped_invalid;
  msg::RelationTransition broken = transition_msg(castle, 4);
  broken.post().contacts()[0].environment_face(0x80000000u);
  worlds_.write(world_msg(castle.post, 4));
  worlds_.write(world_msg(castle.post, 5));
  transitions_.write(broken);
  transitions_.write(transition_msg(castle, 5));
  ASSERT_TRUE(wait_for_plans(5));
  EXPECT_TRUE(received_[4].empty());
  EXPECT_EQ(participant_.health().snapshot().dropped_invalid, dropped_before + 1);
  EXPECT_EQ(received_[5].front().status(), msg::PLAN_OK);
  EXPECT_TRUE(received_[3].empty());
  EXPECT_TRUE(received_[6].empty());
}

TEST_F(PlannerNodeTest, AFailedTransitionGivesAFailedPlanThatSaysWhy) {
  Scene castle =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  castle.transition.status = relation_classifier::TransitionStatus::kFailed;
  castle.transition.reason = "no path from S to A";
  castle.transition.path.clear();
  worlds_.write(world_msg(castle.post, 1));
  transitions_.write(transition_msg(castle, 1));
  ASSERT_TRUE(wait_for_plans(1));
  const msg::TaskPlan& plan = received_[1].front();
  EXPECT_EQ(plan.status(), msg::PLAN_FAILED);
  EXPECT_EQ(plan.reason(), "transition failed: no path from S to A");
  EXPECT_EQ(plan.manipulated_instance_id(), "castle-1");
  EXPECT_TRUE(plan.steps().empty());
  // Not the planner's own error: nothing is recorded against it.
  EXPECT_EQ(participant_.health().snapshot().last_error, "");
}

TEST_F(PlannerNodeTest, WaitsForThePostWorldModel) {
  const Scene stick = SceneBuilder()
                          .object("block-2", "block", at(0.1, 0.0, 0.02))
                          .from_warehouse("stick-1", {at(0.1, 0.0, 0.15), at(0.1, 0.0, 0.055)});
  transitions_.write(transition_msg(stick, 1));
  // Nothing can be planned without the post world; then it comes.
  EXPECT_FALSE(loop_.run_until([&] { return !received_[1].empty(); }, 300ms));
  worlds_.write(world_msg(stick.post, 1));
  ASSERT_TRUE(wait_for_plans(1));
  const TaskPlan plan = from_msg(received_[1].front());
  ASSERT_TRUE(plan.ok()) << plan.reason;
  EXPECT_EQ(plan.steps.back().task_model, TaskModelKind::kSToE);
  EXPECT_EQ(plan.steps.back().macro, MotionMacro::kInsertInto);
}

}  // namespace
}  // namespace apo::planner
