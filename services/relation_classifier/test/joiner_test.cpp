#include "apo/relation_classifier/joiner.hpp"

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

WorldModel initial() { return world({table()}, "", WorldPhase::kPre, 1); }

WorldModel post(std::uint64_t k, double castle_x) {
  return world({table(), object("castle-1", "castle", at(castle_x, 0, 0.04))}, "castle-1",
               WorldPhase::kPost, k);
}

TEST(relation_joiner, FirstSegmentUsesTheInitialScene) {
  WorldModelJoiner joiner(initial());
  const auto out = joiner.add(post(1, 0.0), 42);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].segment_id, 1u);
  EXPECT_EQ(out[0].pre.objects.size(), 1u);
  EXPECT_EQ(out[0].pre.phase, WorldPhase::kPre);
  EXPECT_EQ(out[0].post_stamp_ns, 42u);
}

TEST(relation_joiner, PreOfSegmentKIsThePostOfKMinusOne) {
  WorldModelJoiner joiner(initial());
  EXPECT_TRUE(joiner.add(post(2, 0.1)).empty());  // waits for segment 1's post
  EXPECT_EQ(joiner.waiting(), 1u);
  const auto out = joiner.add(post(1, 0.0));
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].segment_id, 1u);
  EXPECT_EQ(out[1].segment_id, 2u);
  EXPECT_DOUBLE_EQ(out[1].pre.objects[1].X_WO.translation().x(), 0.0);
  EXPECT_DOUBLE_EQ(out[1].post.objects[1].X_WO.translation().x(), 0.1);
  EXPECT_EQ(joiner.waiting(), 0u);
}

TEST(relation_joiner, DuplicatesAreHandedOutOnce) {
  WorldModelJoiner joiner(initial());
  EXPECT_EQ(joiner.add(post(1, 0.0)).size(), 1u);
  EXPECT_TRUE(joiner.add(post(1, 0.0), 99).empty());
  // A pre world equal to the previous post changes nothing; a different one does.
  EXPECT_EQ(joiner.add(post(2, 0.1)).size(), 1u);
  WorldModel pre2 = post(1, 0.0);
  pre2.segment_id = 2;
  pre2.phase = WorldPhase::kPre;
  EXPECT_TRUE(joiner.add(pre2).empty());
  pre2.objects[1].X_WO = at(0.05, 0, 0.04);
  const auto out = joiner.add(pre2);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_DOUBLE_EQ(out[0].pre.objects[1].X_WO.translation().x(), 0.05);
}

TEST(relation_joiner, ExplicitPreWinsOverThePreviousPost) {
  WorldModelJoiner joiner;
  WorldModel pre1 = world({table()}, "", WorldPhase::kPre, 1);
  EXPECT_TRUE(joiner.add(post(1, 0.0)).empty());  // no initial scene: waits
  EXPECT_EQ(joiner.add(pre1).size(), 1u);
  WorldModel pre2 = world({table()}, "", WorldPhase::kPre, 2);
  EXPECT_TRUE(joiner.add(pre2).empty());  // no post yet
  const auto out = joiner.add(post(2, 0.1));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].pre.objects.size(), 1u);  // pre2, not post(1)
}

TEST(relation_joiner, OldSegmentsAreForgotten) {
  WorldModelJoiner joiner(initial(), 3);
  for (std::uint64_t k = 1; k <= 10; ++k) {
    EXPECT_EQ(joiner.add(post(k, 0.01 * static_cast<double>(k))).size(), 1u) << k;
  }
  EXPECT_EQ(joiner.waiting(), 0u);
}

}  // namespace
}  // namespace apo::relation_classifier
