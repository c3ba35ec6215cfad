#include "apo/planner/join.hpp"

#include <chrono>

#include <gtest/gtest.h>

namespace apo::planner {
namespace {

using namespace std::chrono_literals;
using Clock = InputJoin::Clock;

WorldModel world(std::uint64_t segment, WorldPhase phase) {
  WorldModel w;
  w.segment_id = segment;
  w.phase = phase;
  return w;
}

relation_classifier::Transition transition(const char* id) {
  relation_classifier::Transition t;
  t.manipulated_instance_id = id;
  return t;
}

TEST(InputJoin, WaitsForThePostWorldAndUsesTheInitialSceneForSegmentOne) {
  InputJoin join(world(1, WorldPhase::kPre), 2s);
  const Clock::time_point t0 = Clock::now();
  join.add_transition(1, transition("castle-1"), t0);
  EXPECT_TRUE(join.take_ready(t0).empty());
  join.add_world(world(1, WorldPhase::kPost));
  const auto jobs = join.take_ready(t0);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].segment_id, 1u);
  EXPECT_EQ(jobs[0].pre_source, "initial scene");
  EXPECT_EQ(jobs[0].transition->manipulated_instance_id, "castle-1");
  // Taken: nothing new until an input changes.
  EXPECT_TRUE(join.take_ready(t0).empty());
  join.add_world(world(1, WorldPhase::kPre));
  const auto again = join.take_ready(t0);
  ASSERT_EQ(again.size(), 1u);
  EXPECT_EQ(again[0].pre_source, "pre 1");
}

// A pipeline that runs for days: only the newest max_segments segments are kept, so an old
// segment's inputs are gone and a late input of one is not planned.
TEST(InputJoin, ForgetsSegmentsOlderThanItsBound) {
  InputJoin join(world(1, WorldPhase::kPre), 2s, 4);
  const Clock::time_point t0 = Clock::now();
  for (std::uint64_t k = 1; k <= 10; ++k) {
    join.add_world(world(k, WorldPhase::kPost));
    join.add_transition(k, transition("block-1"), t0);
    const auto jobs = join.take_ready(t0);
    ASSERT_EQ(jobs.size(), 1u) << "segment " << k;
    EXPECT_EQ(jobs[0].segment_id, k);
  }
  // Segment 5 is more than 4 older than the newest (10): its replaced transition is forgotten.
  join.add_transition(5, transition("block-1"), t0);
  EXPECT_TRUE(join.take_ready(t0).empty());
  // Segment 8 is kept: a replaced transition is planned again, from the post world of 7.
  join.add_transition(8, transition("block-1"), t0);
  const auto jobs = join.take_ready(t0);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].segment_id, 8u);
  EXPECT_EQ(jobs[0].pre_source, "post 7");
}

TEST(InputJoin, PreWorldOfALaterSegment) {
  InputJoin join(world(1, WorldPhase::kPre), 2s);
  const Clock::time_point t0 = Clock::now();
  join.add_transition(3, transition("block-1"), t0);
  join.add_world(world(3, WorldPhase::kPost));
  EXPECT_TRUE(join.take_ready(t0).empty());  // waits for a pre world
  join.add_world(world(2, WorldPhase::kPost));
  auto jobs = join.take_ready(t0);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre_source, "post 2");
  EXPECT_EQ(jobs[0].pre->segment_id, 2u);
  // A replaced transition is planned again.
  join.add_transition(3, transition("block-1"), t0);
  EXPECT_EQ(join.take_ready(t0).size(), 1u);
}

TEST(InputJoin, WithoutAPreWorldThePostStandsInAfterTheTimeout) {
  InputJoin join(world(1, WorldPhase::kPre), 2s);
  const Clock::time_point t0 = Clock::now();
  join.add_transition(5, transition("stick-1"), t0);
  join.add_world(world(5, WorldPhase::kPost));
  EXPECT_TRUE(join.take_ready(t0 + 1s).empty());
  const auto jobs = join.take_ready(t0 + 2s);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].pre, jobs[0].post);
  EXPECT_EQ(jobs[0].pre_source, "post 5 (no pre world arrived)");
}

}  // namespace
}  // namespace apo::planner
