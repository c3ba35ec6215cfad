#include <unistd.h>

#include <chrono>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/dds/conversions.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"
#include "relation_classifier_node.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace std::chrono_literals;
using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

// The node on its own participant, and a second participant for the test's writer and reader,
// as if they were other processes.
class NodeTest : public ::testing::Test {
 protected:
  NodeTest()
      : node_participant_("relation-classifier", {.domain_id = test_domain()}),
        test_participant_("relation-classifier-test", {.domain_id = test_domain()}),
        loop_(&node_participant_.health()),
        context_(
            info_, node_participant_, loop_,
            {{"model_directory", models_dir().string()}, {"workcell", workcell_file().string()}},
            "test"),
        node_(context_),
        writer_(test_participant_, dds::kWorldModel),
        reader_(test_participant_, dds::kRelationTransition) {
    loop_.on(reader_, [this](msg::RelationTransition& m) { received_.push_back(from_msg(m)); });
    EXPECT_TRUE(writer_.wait_for_readers(1, 10s));
  }

  void publish(const WorldModel& w) { writer_.write(dds::to_msg(w)); }
  void publish(const msg::WorldModel& m) { writer_.write(m); }

  bool wait_for(std::size_t n) {
    return loop_.run_until([&] { return received_.size() >= n; }, 20s);
  }
  bool wait_for_dropped(std::uint64_t n) {
    return loop_.run_until(
        [&] { return node_participant_.health().snapshot().dropped_invalid >= n; }, 20s);
  }

  // Segment 1: the castle from the warehouse onto the work table (the a priori scene is pre).
  static WorldModel castle_placed() {
    WorldModel w = initial_world_model(workcell());
    w.phase = WorldPhase::kPost;
    w.manipulated_instance_id = "castle-1";
    w.find("castle-1")->X_WO = at(0, 0, 0.04);
    w.find("castle-1")->observed = true;
    return w;
  }
  // Segment 2: then the block onto the castle.
  static WorldModel block_placed() {
    WorldModel w = castle_placed();
    w.segment_id = 2;
    w.manipulated_instance_id = "block-1";
    w.find("block-1")->X_WO = at(0.02, 0, 0.10);
    return w;
  }

  dds::ServiceInfo info_{.name = "relation-classifier", .implementation = "", .summary = "test"};
  dds::Participant node_participant_;
  dds::Participant test_participant_;
  dds::Loop loop_;
  dds::ServiceContext context_;
  RelationClassifierNode node_;
  dds::Writer<msg::WorldModel> writer_;
  dds::Reader<msg::RelationTransition> reader_;
  std::vector<Transition> received_;
};

std::string letters(const Transition& t) {
  std::string s;
  for (const PathStep& p : t.path) {
    s += to_letter(p.relation);
  }
  return s;
}

TEST_F(NodeTest, PublishesOneTransitionPerSegment) {
  publish(castle_placed());
  ASSERT_TRUE(wait_for(1));
  EXPECT_EQ(received_[0].manipulated_instance_id, "castle-1");
  EXPECT_EQ(received_[0].post.relation, Relation::kA);
  EXPECT_FALSE(received_[0].pre_in_scene);
  EXPECT_EQ(letters(received_[0]), "SA");
  EXPECT_TRUE(received_[0].X_WO_pre.translation().isApprox(Eigen::Vector3d(0.68, -0.10, 0.04)));

  // Segment 2 has no pre world: segment 1's post is its pre.
  publish(block_placed());
  ASSERT_TRUE(wait_for(2));
  EXPECT_EQ(received_[1].manipulated_instance_id, "block-1");
  EXPECT_EQ(letters(received_[1]), "SA");
  ASSERT_FALSE(received_[1].post.contacts.empty());
  EXPECT_EQ(received_[1].post.contacts[0].environment_instance_id, "castle-1");

  // A duplicate gives nothing new: the next transition to arrive is segment 3's.
  publish(castle_placed());
  WorldModel stick = block_placed();
  stick.segment_id = 3;
  stick.manipulated_instance_id = "stick-1";
  stick.find("block-1")->X_WO = at(0.2, 0, 0.02);
  stick.find("stick-1")->X_WO = at(0.2, 0, 0.06);
  publish(stick);
  ASSERT_TRUE(wait_for(3));
  EXPECT_EQ(received_[2].manipulated_instance_id, "stick-1");
  EXPECT_EQ(received_[2].post.relation, Relation::kE);
  EXPECT_EQ(letters(received_[2]), "SE");
  EXPECT_EQ(received_.size(), 3u);
  EXPECT_EQ(node_participant_.health().snapshot().dropped_invalid, 0u);
}

TEST_F(NodeTest, InvalidWorldModelsAreDroppedAndCountedAndTheServiceGoesOn) {
  // A NaN pose: the reader's validator drops it.
  msg::WorldModel nan = dds::to_msg(castle_placed());
  nan.objects()[2].X_WO().position().x(std::numeric_limits<double>::quiet_NaN());
  publish(nan);
  ASSERT_TRUE(wait_for_dropped(1));

  // An unknown model: valid on the wire, rejected by the classifier.
  WorldModel unknown = castle_placed();
  unknown.find("castle-1")->model_id = "teapot";
  publish(unknown);
  ASSERT_TRUE(wait_for_dropped(2));
  EXPECT_NE(node_participant_.health().snapshot().last_error.find("teapot"), std::string::npos)
      << node_participant_.health().snapshot().last_error;

  // A post world model without a manipulated object.
  WorldModel unmarked = block_placed();
  unmarked.manipulated_instance_id.reset();
  publish(unmarked);
  ASSERT_TRUE(wait_for_dropped(3));
  EXPECT_NE(node_participant_.health().snapshot().last_error.find("no manipulated object"),
            std::string::npos);

  // Valid ones after them still work (segment 1 again, now correct; then segment 2).
  publish(castle_placed());
  ASSERT_TRUE(wait_for(1));
  EXPECT_EQ(letters(received_[0]), "SA");
  publish(block_placed());
  ASSERT_TRUE(wait_for(2));
  EXPECT_EQ(received_[1].manipulated_instance_id, "block-1");
}

}  // namespace
}  // namespace apo::relation_classifier
