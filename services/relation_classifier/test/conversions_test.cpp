#include "conversions.hpp"

#include <gtest/gtest.h>

#include "apo/msg/enums.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/identification.hpp"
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

TEST(relation_conversions, EnumsAndTheEmptyRegion) {
  for (const Relation r : kAllRelations) {
    EXPECT_EQ(from_msg(to_msg(r)), r);
    EXPECT_EQ(msg::to_string(to_msg(r)), std::string(1, to_letter(r)));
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
