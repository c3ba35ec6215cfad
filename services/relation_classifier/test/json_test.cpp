// JSON forms of the classifier's results (apo classify's output).

#include "apo/relation_classifier/json.hpp"

#include <gtest/gtest.h>

#include "apo/relation_classifier/identification.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

TEST(relation_json, TransitionHasEveryField) {
  Transition t = identify_transition(nullptr, block_in_corner(), shapes(), &workcell());
  nlohmann::json j = transition_to_json(t);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["reason"], "");
  EXPECT_EQ(j["world"], nlohmann::json::array());
  EXPECT_EQ(j["repairs"], nlohmann::json::array());
  EXPECT_EQ(j["manipulated_instance_id"], "block-1");

  CorrectedObject block;
  block.instance_id = "block-1";
  block.model_id = "block";
  block.X_WO_observed = at(0.0, 0.0, 0.021);
  block.X_WO = at(0.0, 0.0, 0.02);
  block.depends_on = "castle-w";
  block.placed_in_segment = 3;
  block.contacts = {{.face = 0, .other_instance_id = "work-table", .other_face = 5}};
  t.world = {block};
  t.repairs = {{.contact = t.post.contacts.front(), .added = true, .reason = "missed"}};
  t.status = TransitionStatus::kFailed;
  t.reason = "no path";
  j = transition_to_json(t);
  EXPECT_EQ(j["status"], "failed");
  EXPECT_EQ(j["reason"], "no path");
  ASSERT_EQ(j["world"].size(), 1u);
  EXPECT_EQ(j["world"][0]["X_WO_observed"], pose_to_json(block.X_WO_observed));
  EXPECT_EQ(j["world"][0]["X_WO"], pose_to_json(block.X_WO));
  EXPECT_EQ(j["world"][0]["depends_on"], "castle-w");
  EXPECT_EQ(j["world"][0]["placed_in_segment"], 3);
  EXPECT_EQ(j["world"][0]["contacts"][0],
            (nlohmann::json{{"face", 0}, {"other_instance_id", "work-table"}, {"other_face", 5}}));
  ASSERT_EQ(j["repairs"].size(), 1u);
  EXPECT_EQ(j["repairs"][0]["added"], true);
  EXPECT_EQ(j["repairs"][0]["reason"], "missed");
  EXPECT_EQ(j["repairs"][0]["contact"], contact_to_json(t.post.contacts.front()));
}

}  // namespace
}  // namespace apo::relation_classifier
