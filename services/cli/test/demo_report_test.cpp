// apo demo's per-task report: a failed transition ends its task at once; corrected poses and
// contact repairs are shown and summarized.

#include "demo_report.hpp"

#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "apo/dds/conversions.hpp"

namespace apo::cli {
namespace {

std::filesystem::path source_dir() {
  const char* env = std::getenv("APO_SOURCE_DIR");
  return env != nullptr ? env : APO_TEST_SOURCE_DIR;
}

const ModelLibrary& models() {
  static const ModelLibrary library =
      ModelLibrary::load_directory(source_dir() / "deploy" / "models");
  return library;
}

Pose at(double x, double y, double z) {
  Pose X = Pose::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

msg::Header header(std::uint64_t segment) {
  msg::Header h;
  h.segment_id(segment);
  h.frame_id("world");
  return h;
}

// The castle onto the work table, segment 1.
Truth truth() {
  Truth t;
  t.scenario = "test";
  TruthTask task;
  task.segment_id = 1;
  task.instance_id = "castle-1";
  task.model_id = "castle";
  task.X_WO_pre = at(0.68, -0.1, 0.04);
  task.X_WO_post = at(0.0, 0.0, 0.04);
  task.first_frame = 10;
  task.last_frame = 40;
  task.expected_path = "SA";
  t.tasks.push_back(task);
  return t;
}

msg::WorldModel post_world(const Pose& X_WO_recognized) {
  msg::WorldModel m;
  m.segment_id(1);
  m.phase(msg::WORLD_POST);
  m.header(header(1));
  msg::ObjectInstance castle;
  castle.instance_id("castle-1");
  castle.model_id("castle");
  castle.X_WO(dds::to_msg(X_WO_recognized));
  castle.fit_inlier_ratio(1.0);
  castle.observed(true);
  m.objects().push_back(castle);
  m.manipulated_instance_id("castle-1");
  return m;
}

msg::RelationTransition transition() {
  msg::RelationTransition m;
  m.segment_id(1);
  m.header(header(1));
  m.manipulated_instance_id("castle-1");
  m.model_id("castle");
  m.pre().relation(msg::RELATION_S);
  m.post().relation(msg::RELATION_A);
  for (const msg::Relation r : {msg::RELATION_S, msg::RELATION_A}) {
    msg::PathStep s;
    s.relation(r);
    m.path().push_back(s);
  }
  return m;
}

class DemoReportTest : public ::testing::Test {
 protected:
  DemoReportTest() : tracker_(models(), 1.0, RecognitionTolerance{}) {
    tracker_.set_truth(truth());
  }
  DemoTracker tracker_;
};

TEST_F(DemoReportTest, AFailedTransitionFailsItsTaskAtOnce) {
  tracker_.on_world(post_world(at(0.0, 0.0, 0.0405)));
  msg::RelationTransition m = transition();
  m.status(msg::TRANSITION_FAILED);
  m.reason("the contacts admit no consistent configuration");
  m.path().clear();
  tracker_.on_transition(m);

  // No plan, no result: the task is done (and failed) all the same.
  EXPECT_TRUE(tracker_.all_done());
  EXPECT_EQ(tracker_.done_count(), 1u);
  EXPECT_EQ(tracker_.ok_count(), 0u);
  EXPECT_FALSE(tracker_.all_ok());
  EXPECT_EQ(tracker_.take_finished(), std::vector<std::uint64_t>{1});
  EXPECT_TRUE(tracker_.take_finished().empty());
  EXPECT_TRUE(tracker_.stuck_report().empty());

  const std::string text = tracker_.task_text(1);
  EXPECT_NE(text.find("castle-1 (castle): FAILED"), std::string::npos) << text;
  EXPECT_NE(text.find("  relation    transition FAILED: the contacts admit no consistent "
                      "configuration\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("  plan        (none: the transition failed)"), std::string::npos) << text;

  const nlohmann::json j = tracker_.task_json(1);
  EXPECT_TRUE(j["done"].get<bool>());
  EXPECT_FALSE(j["ok"].get<bool>());
  EXPECT_FALSE(j["relation_as_expected"].get<bool>());
  EXPECT_EQ(j["relation"]["status"], "failed");
  EXPECT_EQ(j["relation"]["reason"], "the contacts admit no consistent configuration");
  EXPECT_EQ(j["relation"]["path"], nlohmann::json::array());
  EXPECT_EQ(j["problems"],
            nlohmann::json({"transition failed: the contacts admit no consistent configuration"}));

  // The planner's failed plan and the executor's rejection that follow name nothing new.
  msg::TaskPlan plan;
  plan.segment_id(1);
  plan.header(header(1));
  plan.status(msg::PLAN_FAILED);
  plan.reason("transition failed: the contacts admit no consistent configuration");
  tracker_.on_plan(plan);
  msg::ExecutionResult result;
  result.segment_id(1);
  result.header(header(1));
  result.final_X_WO(dds::to_msg(truth().tasks[0].X_WO_pre));
  result.verdict(msg::VERDICT_REJECTED);
  result.reason("no plan: " + plan.reason());
  tracker_.on_result(result, 0);
  EXPECT_EQ(tracker_.task_json(1)["problems"].size(), 1u);
  EXPECT_TRUE(tracker_.take_finished().empty());
}

TEST_F(DemoReportTest, CorrectedPoseAndRepairsAreReported) {
  tracker_.on_world(post_world(at(0.0, 0.0, 0.0405)));  // recognized 0.5 mm high
  msg::RelationTransition m = transition();
  m.X_WO_post(dds::to_msg(at(0.0001, 0.0, 0.04)));  // corrected: 0.1 mm off
  msg::CorrectedObject castle;
  castle.instance_id("castle-1");
  castle.model_id("castle");
  castle.X_WO_observed(dds::to_msg(at(0.0, 0.0, 0.0405)));
  castle.X_WO(m.X_WO_post());
  m.world().push_back(castle);
  msg::ContactRepair repair;
  repair.contact().manipulated_face(3);
  repair.contact().environment_instance_id("work-table");
  repair.contact().environment_face(5);
  repair.added(false);
  repair.reason("1.8 mm apart at the corrected pose");
  m.repairs().push_back(repair);
  tracker_.on_transition(m);
  EXPECT_FALSE(tracker_.all_done());  // a good transition waits for the result

  const std::string text = tracker_.task_text(1);
  EXPECT_NE(text.find("0.50 mm, 0.00° from the true pose, corrected 0.10 mm, 0.00°"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("  repair      dropped contact 3 on work-table.5: 1.8 mm apart at the "
                      "corrected pose\n"),
            std::string::npos)
      << text;

  const nlohmann::json j = tracker_.task_json(1);
  EXPECT_NEAR(j["recognition"]["position_error_m"].get<double>(), 0.0005, 1e-9);
  ASSERT_TRUE(j["recognition"]["corrected"].is_object());
  EXPECT_NEAR(j["recognition"]["corrected"]["position_error_m"].get<double>(), 0.0001, 1e-9);
  EXPECT_EQ(j["recognition"]["corrected"]["X_WO"], pose_to_json(at(0.0001, 0.0, 0.04)));
  EXPECT_EQ(j["relation"]["status"], "ok");
  ASSERT_EQ(j["relation"]["repairs"].size(), 1u);
  EXPECT_EQ(j["relation"]["repairs"][0],
            (nlohmann::json{{"added", false},
                            {"manipulated_face", 3},
                            {"environment_instance_id", "work-table"},
                            {"environment_face", 5},
                            {"reason", "1.8 mm apart at the corrected pose"}}));
}

TEST_F(DemoReportTest, WithoutCorrectionsNothingMoreIsShown) {
  tracker_.on_world(post_world(at(0.0, 0.0, 0.0405)));
  tracker_.on_transition(transition());
  const std::string text = tracker_.task_text(1);
  EXPECT_EQ(text.find("corrected"), std::string::npos) << text;
  EXPECT_EQ(text.find("repair"), std::string::npos) << text;
  EXPECT_TRUE(tracker_.task_json(1)["recognition"]["corrected"].is_null());
  EXPECT_EQ(tracker_.task_json(1)["relation"]["repairs"], nlohmann::json::array());
}

}  // namespace
}  // namespace apo::cli
