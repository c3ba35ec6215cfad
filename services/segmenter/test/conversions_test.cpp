#include "conversions.hpp"

#include <gtest/gtest.h>

#include "apo/msg/validate.hpp"

namespace apo::segmenter {
namespace {

TEST(SegmenterConversionsTest, EventRoundTrip) {
  const SegmentEvent e{.kind = EventKind::kTaskEnded,
                       .segment_id = 3,
                       .first_frame = 100,
                       .last_frame = 190,
                       .start_stamp_ns = 5,
                       .end_stamp_ns = 9,
                       .motion_measure = 0.25,
                       .peak_motion_measure = 0.5,
                       .stamp_ns = 11};
  const msg::SegmentEvent m = to_msg(e);
  EXPECT_TRUE(msg::validate(m).ok()) << msg::validate(m).error;
  EXPECT_EQ(m.header().segment_id(), 3U);
  EXPECT_EQ(m.kind(), msg::SEGMENT_TASK_ENDED);
  const SegmentEvent back = from_msg(m);
  EXPECT_EQ(back.kind, e.kind);
  EXPECT_EQ(back.segment_id, e.segment_id);
  EXPECT_EQ(back.first_frame, e.first_frame);
  EXPECT_EQ(back.last_frame, e.last_frame);
  EXPECT_EQ(back.start_stamp_ns, e.start_stamp_ns);
  EXPECT_EQ(back.end_stamp_ns, e.end_stamp_ns);
  EXPECT_EQ(back.motion_measure, e.motion_measure);
  EXPECT_EQ(back.peak_motion_measure, e.peak_motion_measure);
  EXPECT_EQ(back.stamp_ns, e.stamp_ns);
  for (const EventKind k :
       {EventKind::kTaskStarted, EventKind::kTaskEnded, EventKind::kSceneStable}) {
    EXPECT_EQ(from_msg(to_msg(k)), k);
  }
}

TEST(SegmenterConversionsTest, CaptureRequests) {
  const msg::CaptureRequest post =
      to_msg(CaptureCommand{.purpose = CapturePurpose::kPostSegment, .segment_id = 2}, 7);
  EXPECT_TRUE(msg::validate(post).ok());
  EXPECT_EQ(post.purpose(), msg::CAPTURE_POST_SEGMENT);
  EXPECT_EQ(post.header().segment_id(), 2U);
  EXPECT_EQ(post.capture_id(), 7U);
  const msg::CaptureRequest initial = to_msg(CaptureCommand{}, 1);
  EXPECT_TRUE(msg::validate(initial).ok());
  EXPECT_EQ(initial.purpose(), msg::CAPTURE_INITIAL);
}

// The frame is a view of the message's bytes with its step.
TEST(SegmenterConversionsTest, FrameView) {
  msg::Image m;
  m.width(4);
  m.height(2);
  m.step(6);
  m.frame_index(9);
  m.data() = {1, 2, 3, 4, 0, 0, 5, 6, 7, 8, 0, 0};
  msg::Header h;
  h.stamp_ns(77);
  m.header(h);
  const Frame f = frame_view(m);
  EXPECT_EQ(f.index, 9U);
  EXPECT_EQ(f.stamp_ns, 77U);
  EXPECT_EQ(f.image.cols, 4);
  EXPECT_EQ(f.image.rows, 2);
  EXPECT_EQ(f.image.at<std::uint8_t>(1, 0), 5);
  EXPECT_EQ(f.image.data, m.data().data());
}

}  // namespace
}  // namespace apo::segmenter
