#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "apo/msg/enums.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

void expect_same(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(a[i].isApprox(b[i], 1e-12));
  }
}

void expect_same(const RelationState& a, const RelationState& b) {
  EXPECT_EQ(a.relation, b.relation);
  EXPECT_EQ(a.dof, b.dof);
  ASSERT_EQ(a.contacts.size(), b.contacts.size());
  for (std::size_t i = 0; i < a.contacts.size(); ++i) {
    EXPECT_EQ(a.contacts[i].manipulated_face, b.contacts[i].manipulated_face);
    EXPECT_EQ(a.contacts[i].environment_instance_id, b.contacts[i].environment_instance_id);
    EXPECT_EQ(a.contacts[i].environment_face, b.contacts[i].environment_face);
    EXPECT_TRUE(a.contacts[i].normal_W.isApprox(b.contacts[i].normal_W, 1e-12));
    EXPECT_DOUBLE_EQ(a.contacts[i].overlap_area_m2, b.contacts[i].overlap_area_m2);
  }
  expect_same(a.region.maintaining, b.region.maintaining);
  expect_same(a.region.pure_detaching, b.region.pure_detaching);
  expect_same(a.region.constraint, b.region.constraint);
  EXPECT_EQ(a.region.empty, b.region.empty);
}

TEST(relation_conversions, TransitionRoundTripsThroughTheMessage) {
  for (const WorldModel& w : {block_in_corner(), stick_into_blind_hole(), castle_in_the_air()}) {
    const Transition t = identify_transition(nullptr, w, shapes(), &workcell());
    const msg::RelationTransition m = to_msg(t, 7);
    EXPECT_EQ(m.segment_id(), 7u);
    EXPECT_EQ(m.header().segment_id(), 7u);
    EXPECT_EQ(m.header().frame_id(), "world");
    const msg::Validation v = msg::validate(m);
    EXPECT_TRUE(v.ok()) << v.error;
    const Transition back = from_msg(m);
    EXPECT_EQ(back.manipulated_instance_id, t.manipulated_instance_id);
    EXPECT_EQ(back.model_id, t.model_id);
    EXPECT_TRUE(back.X_WO_pre.isApprox(t.X_WO_pre, 1e-12));
    EXPECT_TRUE(back.X_WO_post.isApprox(t.X_WO_post, 1e-12));
    EXPECT_EQ(back.pre_in_scene, t.pre_in_scene);
    expect_same(back.pre, t.pre);
    expect_same(back.post, t.post);
    ASSERT_EQ(back.path.size(), t.path.size());
    for (std::size_t i = 0; i < t.path.size(); ++i) {
      EXPECT_EQ(back.path[i].relation, t.path[i].relation);
      EXPECT_TRUE(back.path[i].X_WO.isApprox(t.path[i].X_WO, 1e-12));
      EXPECT_TRUE(back.path[i].motion_W.isApprox(t.path[i].motion_W, 1e-12) ||
                  (back.path[i].motion_W.isZero() && t.path[i].motion_W.isZero()));
    }
  }
}

TEST(relation_conversions, MessageRoundTripsThroughTheCoreTypes) {
  const msg::RelationTransition m = msg::testing::sample<msg::RelationTransition>();
  const msg::RelationTransition back = to_msg(from_msg(m), m.segment_id());
  nlohmann::json expected = msg::to_json(m);
  nlohmann::json actual = msg::to_json(back);
  // The header's stamp and sequence number are the caller's.
  expected.erase("header");
  actual.erase("header");
  EXPECT_EQ(actual, expected);
}

// A transition as the fine localization and the repair leave it: every new field set.
Transition corrected_transition() {
  Transition t = identify_transition(nullptr, block_in_corner(), shapes(), &workcell());
  CorrectedObject moved;
  moved.instance_id = t.manipulated_instance_id;
  moved.model_id = t.model_id;
  moved.X_WO_observed = t.X_WO_post;
  moved.X_WO_observed.translation().z() += 0.0015;
  moved.X_WO = t.X_WO_post;
  moved.depends_on = "castle-w";
  moved.placed_in_segment = 7;
  moved.contacts = {FaceContact{.face = 0, .other_instance_id = "work-table", .other_face = 5},
                    FaceContact{.face = 3, .other_instance_id = "castle-w", .other_face = 1}};
  CorrectedObject table;
  table.instance_id = "work-table";
  table.model_id = "work_table";
  t.world = {table, moved};
  ContactRepair dropped;
  dropped.contact = t.post.contacts.front();
  dropped.contact.environment_face = 4;
  dropped.reason = "the faces are 1.8 mm apart in the corrected configuration";
  ContactRepair added = dropped;
  added.added = true;
  added.reason = "kept from the previous task's contacts";
  t.repairs = {dropped, added};
  return t;
}

TEST(relation_conversions, CorrectedWorldAndRepairsRoundTrip) {
  const Transition t = corrected_transition();
  const msg::RelationTransition m = to_msg(t, 7);
  const msg::Validation v = msg::validate(m);
  ASSERT_TRUE(v.ok()) << v.error;
  EXPECT_EQ(m.status(), msg::TRANSITION_OK);
  ASSERT_EQ(m.world().size(), 2u);
  EXPECT_EQ(m.world()[1].placed_in_segment(), 7u);
  const Transition back = from_msg(m);
  EXPECT_EQ(back.status, TransitionStatus::kOk);
  EXPECT_EQ(back.reason, "");
  ASSERT_EQ(back.world.size(), t.world.size());
  for (std::size_t i = 0; i < t.world.size(); ++i) {
    const CorrectedObject& a = t.world[i];
    const CorrectedObject& b = back.world[i];
    EXPECT_EQ(b.instance_id, a.instance_id);
    EXPECT_EQ(b.model_id, a.model_id);
    EXPECT_TRUE(b.X_WO_observed.isApprox(a.X_WO_observed, 1e-12));
    EXPECT_TRUE(b.X_WO.isApprox(a.X_WO, 1e-12));
    EXPECT_EQ(b.depends_on, a.depends_on);
    EXPECT_EQ(b.placed_in_segment, a.placed_in_segment);
    EXPECT_EQ(b.contacts, a.contacts);
  }
  ASSERT_EQ(back.repairs.size(), t.repairs.size());
  for (std::size_t i = 0; i < t.repairs.size(); ++i) {
    EXPECT_EQ(back.repairs[i].added, t.repairs[i].added);
    EXPECT_EQ(back.repairs[i].reason, t.repairs[i].reason);
    EXPECT_EQ(back.repairs[i].contact.environment_face, t.repairs[i].contact.environment_face);
    EXPECT_EQ(back.repairs[i].contact.environment_instance_id,
              t.repairs[i].contact.environment_instance_id);
    EXPECT_TRUE(back.repairs[i].contact.normal_W.isApprox(t.repairs[i].contact.normal_W, 1e-12));
  }
  // And the message survives the way back.
  EXPECT_EQ(to_msg(back, 7), m);
}

TEST(relation_conversions, AFailedTransitionTravelsWithItsReasonWithinTheLimit) {
  Transition t;
  t.status = TransitionStatus::kFailed;
  t.reason = "the contacts admit no consistent configuration";
  msg::RelationTransition m = to_msg(t, 3);
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.status(), msg::TRANSITION_FAILED);
  EXPECT_TRUE(m.path().empty());
  const Transition back = from_msg(m);
  EXPECT_EQ(back.status, TransitionStatus::kFailed);
  EXPECT_EQ(back.reason, t.reason);

  t.reason = std::string(5000, 'x');
  t.repairs.push_back(ContactRepair{.contact = {.environment_instance_id = "castle-w"},
                                    .reason = std::string(3000, 'y')});
  m = to_msg(t, 3);
  EXPECT_EQ(m.reason().size(), msg::Limits::kMaxTextLength);
  EXPECT_EQ(m.reason().substr(m.reason().size() - 3), "...");
  EXPECT_EQ(m.repairs()[0].reason().size(), msg::Limits::kMaxTextLength);
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
}

TEST(relation_conversions, FaceIndicesBeyondIntAreRejected) {
  const msg::RelationTransition good = to_msg(corrected_transition(), 4);
  msg::RelationTransition m = good;
  m.post().contacts()[0].manipulated_face(0xFFFFFFFFu);
  EXPECT_THROW(from_msg(m), std::invalid_argument);
  m = good;
  m.world()[1].contacts()[0].other_face(0x80000000u);
  EXPECT_THROW(from_msg(m), std::invalid_argument);
  m = good;
  m.repairs()[0].contact().environment_face(0x80000000u);
  EXPECT_THROW(from_msg(m), std::invalid_argument);
}

TEST(relation_conversions, EnumsAndTheEmptyRegion) {
  for (const Relation r : kAllRelations) {
    EXPECT_EQ(from_msg(to_msg(r)), r);
    EXPECT_EQ(msg::to_string(to_msg(r)), std::string(1, to_letter(r)));
  }
  for (const TransitionStatus s : {TransitionStatus::kOk, TransitionStatus::kFailed}) {
    EXPECT_EQ(from_msg(to_msg(s)), s);
  }
  RelationState enclosed;
  enclosed.relation = Relation::kI;
  enclosed.dof = paper_dof(Relation::kI);
  EXPECT_TRUE(from_msg(to_msg(enclosed)).region.empty);
  const Dof d{1, 1, 1};
  EXPECT_EQ(from_msg(to_msg(d)), d);
}

}  // namespace
}  // namespace apo::relation_classifier
