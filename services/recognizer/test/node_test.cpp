// The node in-process with the PCL fitter: range images in, world models out, bad input
// dropped and counted while the node keeps running.

#include <unistd.h>

#include <chrono>
#include <limits>
#include <map>
#include <utility>

#include <gtest/gtest.h>

#include "apo/dds/conversions.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/topics.hpp"
#include "apo/recognizer/pcl_fitter.hpp"
#include "range_msg.hpp"
#include "recognizer_node.hpp"
#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace std::chrono_literals;
using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

class NodeTest : public ::testing::Test {
 protected:
  NodeTest()
      : node_participant_("recognizer", {.domain_id = test_domain()}),
        test_participant_("recognizer-test", {.domain_id = test_domain()}),
        loop_(&node_participant_.health()),
        context_(info_, node_participant_, loop_,
                 {{"model_directory", (deploy_dir() / "models").string()},
                  {"workcell", (deploy_dir() / "workcells" / "paper.json").string()},
                  {"fitter", {{"max_refined", 3}}}},
                 "test"),
        node_(context_,
              [](ParamReader& r) {
                return std::make_unique<PclFaceFitter>(read_pcl_fitter_params(r));
              }),
        writer_(test_participant_, dds::kCameraRange),
        reader_(test_participant_, dds::kWorldModel) {
    loop_.on(reader_, [this](msg::WorldModel& m) {
      received_[{m.segment_id(), m.phase()}] = std::make_pair(dds::from_msg(m), m.capture_id());
    });
    EXPECT_TRUE(writer_.wait_for_readers(1, 10s));
  }

  bool wait_for(std::uint64_t segment, msg::WorldPhase phase) {
    return loop_.run_until([&] { return received_.count({segment, phase}) != 0; }, 30s);
  }
  bool wait_for_dropped(std::uint64_t n) {
    return loop_.run_until(
        [&] { return node_participant_.health().snapshot().dropped_invalid >= n; }, 30s);
  }

  dds::ServiceInfo info_{.name = "recognizer", .implementation = "pcl", .summary = "test"};
  dds::Participant node_participant_;
  dds::Participant test_participant_;
  dds::Loop loop_;
  dds::ServiceContext context_;
  RecognizerNode node_;
  dds::Writer<msg::RangeImage> writer_;
  dds::Reader<msg::WorldModel> reader_;
  std::map<std::pair<std::uint64_t, msg::WorldPhase>, std::pair<WorldModel, std::uint64_t>>
      received_;
};

TEST_F(NodeTest, PublishesPreAndPostWorldsAndDropsBadCaptures) {
  const Workcell& cell = paper_workcell();
  const WorldModel scene0 = initial_world_model(cell);
  const Pose X_castle = at(0.01, -0.02, 0.04, 0.25);
  const WorldModel scene1 = moved(scene0, "castle-1", X_castle);
  const Pose X_block = at(0.03, -0.02, 0.10, 0.25);
  const WorldModel scene2 = moved(scene1, "block-1", X_block);

  writer_.write(range_msg(capture(scene0, cell, 1), msg::CAPTURE_INITIAL, 0, 1));
  ASSERT_TRUE(wait_for(1, msg::WORLD_PRE));
  EXPECT_EQ(received_.at({1, msg::WORLD_PRE}).second, 1U);
  EXPECT_FALSE(received_.at({1, msg::WORLD_PRE}).first.manipulated_instance_id);

  writer_.write(range_msg(capture(scene1, cell, 2), msg::CAPTURE_POST_SEGMENT, 1, 2));
  ASSERT_TRUE(wait_for(1, msg::WORLD_POST));
  const WorldModel& post1 = received_.at({1, msg::WORLD_POST}).first;
  EXPECT_EQ(received_.at({1, msg::WORLD_POST}).second, 2U);
  ASSERT_EQ(post1.manipulated_instance_id, "castle-1");
  const PoseError e1 =
      symmetric_pose_error(models().get("castle"), X_castle, post1.find("castle-1")->X_WO);
  EXPECT_LT(e1.translation_m, 0.003);
  EXPECT_LT(e1.rotation_rad, 0.035);

  // Bad captures: a size mismatch (the reader's validator), an all-NaN image (the node).
  msg::RangeImage short_data = range_msg(capture(scene2, cell, 3), msg::CAPTURE_POST_SEGMENT, 2, 3);
  short_data.depth_m().pop_back();
  writer_.write(short_data);
  ASSERT_TRUE(wait_for_dropped(1));
  msg::RangeImage all_nan = range_msg(capture(scene2, cell, 3), msg::CAPTURE_POST_SEGMENT, 2, 4);
  std::fill(all_nan.depth_m().begin(), all_nan.depth_m().end(),
            std::numeric_limits<float>::quiet_NaN());
  writer_.write(all_nan);
  ASSERT_TRUE(wait_for_dropped(2));
  EXPECT_EQ(received_.count({2, msg::WORLD_POST}), 0U);

  // The node still runs: segment 2 puts the block on the castle.
  writer_.write(range_msg(capture(scene2, cell, 5), msg::CAPTURE_POST_SEGMENT, 2, 5));
  ASSERT_TRUE(wait_for(2, msg::WORLD_POST));
  const WorldModel& post2 = received_.at({2, msg::WORLD_POST}).first;
  ASSERT_EQ(post2.manipulated_instance_id, "block-1");
  const PoseError e2 =
      symmetric_pose_error(models().get("block"), X_block, post2.find("block-1")->X_WO);
  EXPECT_LT(e2.translation_m, 0.003);
  EXPECT_LT(e2.rotation_rad, 0.035);
  // Its pre world is segment 1's post world.
  ASSERT_TRUE(wait_for(2, msg::WORLD_PRE));
  const WorldModel& pre2 = received_.at({2, msg::WORLD_PRE}).first;
  EXPECT_TRUE(pre2.find("castle-1")->X_WO.isApprox(post1.find("castle-1")->X_WO, 1e-6));
  EXPECT_GE(node_participant_.health().snapshot().dropped_invalid, 2U);
}

}  // namespace
}  // namespace apo::recognizer
