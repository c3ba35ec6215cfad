#include "segmenter_node.hpp"

#include <iostream>
#include <stdexcept>
#include <string>

#include "apo/dds/topics.hpp"
#include "apo/msg/validate.hpp"
#include "apo/segmenter/params.hpp"
#include "conversions.hpp"

namespace apo::segmenter {

SegmenterNode::SegmenterNode(dds::ServiceContext& ctx)
    : SegmenterNode(ctx, params_from_json(ctx.config(), ctx.config_source())) {}

SegmenterNode::SegmenterNode(dds::ServiceContext& ctx, SegmenterParams params)
    : health_(ctx.health()),
      segmenter_(params),
      event_writer_(ctx.participant(), dds::kSegmentEvent),
      capture_writer_(ctx.participant(), dds::kCaptureRequest),
      image_reader_(ctx.participant(), dds::kCameraImage) {
  ctx.loop().on(image_reader_, [this](msg::Image& image) { on_image(image); });
}

void SegmenterNode::on_image(const msg::Image& image) {
  FrameResult result;
  try {
    result = segmenter_.process(frame_view(image));
  } catch (const std::invalid_argument& e) {
    const std::string error =
        "dropped frame " + std::to_string(image.frame_index()) + ": " + e.what();
    std::cerr << "[warn] " << error << '\n';
    health_.count_invalid(error);
    return;
  }
  if (!result.warning.empty()) {
    std::cerr << "[warn] segmenter: " << result.warning << '\n';
    health_.record_error(result.warning);
  }
  for (const SegmentEvent& e : result.events) {
    publish(e);
  }
  pending_captures_.insert(pending_captures_.end(), result.captures.begin(), result.captures.end());
  flush_captures(image.header().stamp_ns());
}

void SegmenterNode::publish(const SegmentEvent& event) {
  msg::SegmentEvent m = to_msg(event);
  m.header().sequence_number(++event_sequence_);
  if (const msg::Validation v = msg::validate(m); !v.ok()) {
    throw std::runtime_error("produced an invalid segment event: " + v.error);
  }
  event_writer_.write(m);
  std::cerr << "[info] segmenter: segment " << event.segment_id << " " << to_string(event.kind)
            << " (frames " << event.first_frame << ".." << event.last_frame << ", motion "
            << event.motion_measure << ", peak " << event.peak_motion_measure << ")\n";
}

void SegmenterNode::flush_captures(std::uint64_t stamp_ns) {
  if (pending_captures_.empty() || capture_writer_.matched_readers() == 0) {
    return;
  }
  while (!pending_captures_.empty()) {
    const CaptureCommand c = pending_captures_.front();
    pending_captures_.pop_front();
    ++capture_sequence_;
    msg::CaptureRequest m = to_msg(c, capture_sequence_);
    m.header().stamp_ns(stamp_ns);
    m.header().sequence_number(capture_sequence_);
    capture_writer_.write(m);
    std::cerr << "[info] segmenter: capture request " << capture_sequence_ << " ("
              << (c.purpose == CapturePurpose::kInitial ? "initial" : "post segment") << " "
              << c.segment_id << ")\n";
  }
}

}  // namespace apo::segmenter
