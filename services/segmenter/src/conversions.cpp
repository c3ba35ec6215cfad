#include "conversions.hpp"

namespace apo::segmenter {

Frame frame_view(const msg::Image& m) {
  // The image stays const: cv::Mat has no const view, and nothing here writes through it.
  auto* data = const_cast<std::uint8_t*>(m.data().data());
  return {.index = m.frame_index(),
          .stamp_ns = m.header().stamp_ns(),
          .image = cv::Mat(static_cast<int>(m.height()), static_cast<int>(m.width()), CV_8UC1, data,
                           m.step())};
}

msg::SegmentEventKind to_msg(EventKind kind) {
  switch (kind) {
    case EventKind::kTaskStarted:
      return msg::SEGMENT_TASK_STARTED;
    case EventKind::kTaskEnded:
      return msg::SEGMENT_TASK_ENDED;
    case EventKind::kSceneStable:
      return msg::SEGMENT_SCENE_STABLE;
  }
  return msg::SEGMENT_TASK_STARTED;
}

EventKind from_msg(msg::SegmentEventKind kind) {
  switch (kind) {
    case msg::SEGMENT_TASK_STARTED:
      return EventKind::kTaskStarted;
    case msg::SEGMENT_TASK_ENDED:
      return EventKind::kTaskEnded;
    case msg::SEGMENT_SCENE_STABLE:
      return EventKind::kSceneStable;
  }
  return EventKind::kTaskStarted;
}

msg::SegmentEvent to_msg(const SegmentEvent& e) {
  msg::SegmentEvent m;
  msg::Header header;
  header.stamp_ns(e.stamp_ns);
  header.frame_id("camera");
  header.segment_id(e.segment_id);
  m.header(header);
  m.segment_id(e.segment_id);
  m.kind(to_msg(e.kind));
  m.first_frame(e.first_frame);
  m.last_frame(e.last_frame);
  m.start_stamp_ns(e.start_stamp_ns);
  m.end_stamp_ns(e.end_stamp_ns);
  m.motion_measure(static_cast<float>(e.motion_measure));
  m.peak_motion_measure(static_cast<float>(e.peak_motion_measure));
  return m;
}

SegmentEvent from_msg(const msg::SegmentEvent& m) {
  return {.kind = from_msg(m.kind()),
          .segment_id = m.segment_id(),
          .first_frame = m.first_frame(),
          .last_frame = m.last_frame(),
          .start_stamp_ns = m.start_stamp_ns(),
          .end_stamp_ns = m.end_stamp_ns(),
          .motion_measure = m.motion_measure(),
          .peak_motion_measure = m.peak_motion_measure(),
          .stamp_ns = m.header().stamp_ns()};
}

msg::CaptureRequest to_msg(const CaptureCommand& c, std::uint64_t capture_id) {
  msg::CaptureRequest m;
  msg::Header header;
  header.frame_id("sensor");
  header.segment_id(c.segment_id);
  m.header(header);
  m.capture_id(capture_id);
  m.purpose(c.purpose == CapturePurpose::kInitial ? msg::CAPTURE_INITIAL
                                                  : msg::CAPTURE_POST_SEGMENT);
  return m;
}

}  // namespace apo::segmenter
