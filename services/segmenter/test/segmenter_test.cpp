#include "apo/segmenter/segmenter.hpp"

#include <optional>
#include <stdexcept>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "frames.hpp"

namespace apo::segmenter {
namespace {

using ::testing::HasSubstr;
using testing::Square;
using testing::synthetic_frame;

// Frame k at k / 30 s.
std::uint64_t stamp(std::uint64_t k) { return k * 1'000'000'000ULL / 30; }

// What the segmenter said over a sequence, with the frame index of each output.
struct Outputs {
  struct Timed {
    std::uint64_t at;
    SegmentEvent event;
  };
  struct TimedCapture {
    std::uint64_t at;
    CaptureCommand capture;
  };
  std::vector<Timed> events;
  std::vector<TimedCapture> captures;
  std::vector<std::string> warnings;
};

// One frame of a scripted sequence: the square (if any) and the gain.
struct Shot {
  std::optional<Square> square;
  double gain = 1.0;
};

class Script {
 public:
  Script& quiet(int frames, double gain = 1.0) {
    for (int i = 0; i < frames; ++i) {
      shots_.push_back({std::nullopt, gain});
    }
    return *this;
  }
  // A square crossing the view, moving 8 px per frame.
  Script& motion(int frames) {
    for (int i = 0; i < frames; ++i) {
      shots_.push_back({Square{.x = 100 + 8 * (i % 50), .y = 200}, 1.0});
    }
    return *this;
  }
  Script& flicker(int frames, double amplitude) {
    for (int i = 0; i < frames; ++i) {
      shots_.push_back({std::nullopt, 1.0 + (i % 2 == 0 ? amplitude : -amplitude)});
    }
    return *this;
  }
  const std::vector<Shot>& shots() const { return shots_; }

 private:
  std::vector<Shot> shots_;
};

Outputs run(Segmenter& segmenter, const Script& script, std::uint64_t first_index = 0) {
  Outputs out;
  for (std::size_t i = 0; i < script.shots().size(); ++i) {
    const Shot& shot = script.shots()[i];
    const std::uint64_t k = first_index + i;
    const FrameResult r =
        segmenter.process({.index = k,
                           .stamp_ns = stamp(k),
                           .image = synthetic_frame(k + 1, shot.gain, shot.square)});
    for (const SegmentEvent& e : r.events) {
      out.events.push_back({k, e});
    }
    for (const CaptureCommand& c : r.captures) {
      out.captures.push_back({k, c});
    }
    if (!r.warning.empty()) {
      out.warnings.push_back(r.warning);
    }
  }
  return out;
}

TEST(SegmenterTest, InitialCaptureOnceTheSceneIsQuiet) {
  Segmenter s;
  const Outputs r = run(s, Script().quiet(40));
  ASSERT_EQ(r.captures.size(), 1U);
  EXPECT_EQ(r.captures[0].capture.purpose, CapturePurpose::kInitial);
  EXPECT_EQ(r.captures[0].capture.segment_id, 0U);
  EXPECT_EQ(r.captures[0].at, 15U);  // 0.5 s after frame 0
  EXPECT_TRUE(r.events.empty());
}

// Quiet, a hand for frames 30..69, quiet: started, ended with the exact frames, then stable
// with the post capture after the settle time.
TEST(SegmenterTest, OneTask) {
  Segmenter s;
  const Outputs r = run(s, Script().quiet(30).motion(40).quiet(40));
  ASSERT_EQ(r.events.size(), 3U);
  const SegmentEvent& started = r.events[0].event;
  EXPECT_EQ(started.kind, EventKind::kTaskStarted);
  EXPECT_EQ(started.segment_id, 1U);
  EXPECT_EQ(started.first_frame, 30U);
  EXPECT_EQ(started.last_frame, 0U);
  EXPECT_EQ(started.start_stamp_ns, stamp(30));
  EXPECT_EQ(r.events[0].at, 32U);  // after start_frames measures
  const SegmentEvent& ended = r.events[1].event;
  EXPECT_EQ(ended.kind, EventKind::kTaskEnded);
  EXPECT_EQ(ended.first_frame, 30U);
  EXPECT_EQ(ended.last_frame, 69U);
  EXPECT_EQ(ended.end_stamp_ns, stamp(69));
  EXPECT_EQ(r.events[1].at, 78U);  // end_frames quiet measures after the hand left at 70
  EXPECT_GT(ended.peak_motion_measure, 0.01);
  EXPECT_LT(ended.motion_measure, s.params().end_threshold);
  const SegmentEvent& stable = r.events[2].event;
  EXPECT_EQ(stable.kind, EventKind::kSceneStable);
  EXPECT_EQ(stable.last_frame, 69U);
  EXPECT_EQ(r.events[2].at, 85U);  // 0.5 s after frame 70, the first of the static scene
  ASSERT_EQ(r.captures.size(), 2U);
  EXPECT_EQ(r.captures[1].capture.purpose, CapturePurpose::kPostSegment);
  EXPECT_EQ(r.captures[1].capture.segment_id, 1U);
  EXPECT_EQ(r.captures[1].at, 85U);
  EXPECT_FALSE(s.task_active());
}

TEST(SegmenterTest, TasksAreNumberedInOrder) {
  Segmenter s;
  const Outputs r = run(s, Script().quiet(20).motion(30).quiet(30).motion(30).quiet(30));
  ASSERT_EQ(r.events.size(), 6U);
  EXPECT_EQ(r.events[3].event.segment_id, 2U);
  EXPECT_EQ(r.events[3].event.first_frame, 80U);
  EXPECT_EQ(r.events[4].event.last_frame, 109U);
  ASSERT_EQ(r.captures.size(), 3U);
  EXPECT_EQ(r.captures[2].capture.segment_id, 2U);
  EXPECT_EQ(s.segments(), 2U);
}

// A one-frame flash (two consecutive differences) and pure flicker are no tasks.
TEST(SegmenterTest, FlashesAndFlickerAreNoTasks) {
  Segmenter s;
  Script script;
  script.quiet(30).motion(1).quiet(30).flicker(60, 0.06).quiet(10);
  const Outputs r = run(s, script);
  EXPECT_TRUE(r.events.empty());
  EXPECT_EQ(s.segments(), 0U);
}

// The hand comes back before the scene settled: the same task goes on.
TEST(SegmenterTest, MotionDuringSettlingResumesTheTask) {
  Segmenter s;
  const Outputs r = run(s, Script().quiet(20).motion(20).quiet(10).motion(20).quiet(40));
  ASSERT_EQ(r.events.size(), 5U);
  EXPECT_EQ(r.events[0].event.kind, EventKind::kTaskStarted);
  EXPECT_EQ(r.events[1].event.kind, EventKind::kTaskEnded);
  EXPECT_EQ(r.events[1].event.last_frame, 39U);
  EXPECT_EQ(r.events[2].event.kind, EventKind::kTaskStarted);
  EXPECT_EQ(r.events[2].event.segment_id, 1U);
  EXPECT_EQ(r.events[2].event.first_frame, 20U);
  EXPECT_EQ(r.events[3].event.kind, EventKind::kTaskEnded);
  EXPECT_EQ(r.events[3].event.last_frame, 69U);
  EXPECT_EQ(r.events[4].event.kind, EventKind::kSceneStable);
  ASSERT_EQ(r.captures.size(), 2U);
  EXPECT_EQ(r.captures[1].capture.segment_id, 1U);
}

TEST(SegmenterTest, TaskBeforeTheSceneSettledSkipsTheInitialCapture) {
  Segmenter s;
  const Outputs r = run(s, Script().quiet(3).motion(20).quiet(40));
  ASSERT_FALSE(r.events.empty());
  EXPECT_EQ(r.events[0].event.first_frame, 3U);
  ASSERT_EQ(r.warnings.size(), 1U);
  EXPECT_THAT(r.warnings[0], HasSubstr("no initial capture"));
  ASSERT_EQ(r.captures.size(), 1U);
  EXPECT_EQ(r.captures[0].capture.purpose, CapturePurpose::kPostSegment);
}

// Old or repeated frame indices are ignored; a long gap restarts the difference.
TEST(SegmenterTest, OutOfOrderFramesAndGaps) {
  Segmenter s;
  const cv::Mat image = synthetic_frame(1);
  EXPECT_TRUE(s.process({.index = 10, .stamp_ns = 1, .image = image}).accepted);
  EXPECT_TRUE(s.process({.index = 11, .stamp_ns = 2, .image = image}).motion.has_value());
  const FrameResult repeated = s.process({.index = 11, .stamp_ns = 3, .image = image});
  EXPECT_FALSE(repeated.accepted);
  EXPECT_FALSE(s.process({.index = 5, .stamp_ns = 4, .image = image}).accepted);
  EXPECT_EQ(s.frames_ignored(), 2U);
  // A short gap still compares with the last frame; a long one does not.
  EXPECT_TRUE(s.process({.index = 14, .stamp_ns = 5, .image = image}).motion.has_value());
  const FrameResult after_gap = s.process({.index = 30, .stamp_ns = 6, .image = image});
  EXPECT_FALSE(after_gap.motion.has_value());
  EXPECT_THAT(after_gap.warning, HasSubstr("15 frames missing before frame 30"));
  EXPECT_EQ(s.gap_resets(), 1U);
  EXPECT_TRUE(s.process({.index = 31, .stamp_ns = 7, .image = image}).motion.has_value());
  EXPECT_EQ(s.frames_processed(), 5U);
}

// A gap in the middle of a task keeps the task: it ends once the scene is quiet again.
TEST(SegmenterTest, GapDuringATaskKeepsTheTask) {
  Segmenter s;
  run(s, Script().quiet(20).motion(10));
  ASSERT_TRUE(s.task_active());
  const Outputs r = run(s, Script().motion(10).quiet(30), 100);
  ASSERT_GE(r.events.size(), 2U);
  EXPECT_EQ(r.events[0].event.kind, EventKind::kTaskEnded);
  EXPECT_EQ(r.events[0].event.first_frame, 20U);
  EXPECT_EQ(r.events[0].event.last_frame, 109U);
}

TEST(SegmenterTest, ValidatesParameters) {
  EXPECT_TRUE(Segmenter::validate({}).empty());
  SegmenterParams p;
  p.end_threshold = 0.5;
  p.start_threshold = 0.1;
  p.start_frames = 0;
  p.settle_time_s = -1.0;
  const std::vector<std::string> problems = Segmenter::validate(p);
  EXPECT_EQ(problems.size(), 3U);
  EXPECT_THROW(Segmenter{p}, std::invalid_argument);
}

}  // namespace
}  // namespace apo::segmenter

namespace apo::segmenter {
namespace {

// A restart inside a task (the state restored into a new segmenter, frames missed while it was
// down): the task goes on and ends as segment 1; the next task is segment 2.
TEST(SegmenterRestoreTest, ARestartInsideATaskGoesOnWithTheSameSegment) {
  Segmenter before;
  const Outputs first = run(before, Script().quiet(30).motion(20));
  ASSERT_EQ(first.events.size(), 1U);
  const SegmenterState state = state_from_json(state_to_json(before.snapshot()));
  EXPECT_EQ(state, before.snapshot());
  EXPECT_EQ(state.phase, SegmenterState::Phase::kActive);

  Segmenter after;
  after.restore(state);
  EXPECT_TRUE(after.task_active());
  // 10 frames missed; the hand moves on for 10 more, then quiet, then a second task.
  const Outputs rest = run(after, Script().motion(10).quiet(40).motion(30).quiet(30), 60);
  ASSERT_EQ(rest.events.size(), 5U);
  EXPECT_EQ(rest.events[0].event.kind, EventKind::kTaskEnded);
  EXPECT_EQ(rest.events[0].event.segment_id, 1U);
  EXPECT_EQ(rest.events[0].event.first_frame, 30U);
  EXPECT_EQ(rest.events[1].event.kind, EventKind::kSceneStable);
  EXPECT_EQ(rest.events[2].event.segment_id, 2U);
  ASSERT_EQ(rest.captures.size(), 2U);  // no second initial capture
  EXPECT_EQ(rest.captures[0].capture.segment_id, 1U);
  EXPECT_EQ(rest.captures[1].capture.segment_id, 2U);
}

TEST(SegmenterRestoreTest, ARestartBetweenTasksContinuesTheNumbering) {
  Segmenter before;
  run(before, Script().quiet(20).motion(30).quiet(30));
  ASSERT_EQ(before.segments(), 1U);
  Segmenter after;
  after.restore(before.snapshot());
  const Outputs r = run(after, Script().quiet(10).motion(30).quiet(30), 200);
  ASSERT_EQ(r.events.size(), 3U);
  EXPECT_EQ(r.events[0].event.segment_id, 2U);
  ASSERT_EQ(r.captures.size(), 1U);
  EXPECT_EQ(r.captures[0].capture.segment_id, 2U);
}

TEST(SegmenterRestoreTest, MalformedStatesNameTheProblem) {
  nlohmann::json j = state_to_json(SegmenterState{});
  j.erase("segments");
  EXPECT_THAT([&] { state_from_json(j); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("'segments' is missing")));
  j = state_to_json(SegmenterState{});
  j["phase"] = "dancing";
  EXPECT_THROW(state_from_json(j), std::invalid_argument);
  j["phase"] = "active";  // a task without a segment
  EXPECT_THROW(state_from_json(j), std::invalid_argument);
  j = state_to_json(SegmenterState{});
  j["peak"] = "high";
  EXPECT_THROW(state_from_json(j), std::invalid_argument);
  EXPECT_THROW(state_from_json(nlohmann::json::array()), std::invalid_argument);
}

}  // namespace
}  // namespace apo::segmenter
