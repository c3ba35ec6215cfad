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
  if (const auto directory = state_directory()) {
    state_file_.emplace(*directory / "segmenter.state");
    load_state();
  }
  ctx.loop().on(image_reader_, [this](msg::Image& image) { on_image(image); });
}

void SegmenterNode::on_image(const msg::Image& image) {
  resend_to_new_readers();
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
  if (result.events.empty() && result.captures.empty()) {
    return;
  }
  pending_captures_.insert(pending_captures_.end(), result.captures.begin(), result.captures.end());
  // Saved before the requests go out: a kill after this sends them again after the restart (the
  // same capture ids, so the same images), never loses one.
  save_state();
  for (const SegmentEvent& e : result.events) {
    publish(e);
  }
  flush_captures(image.header().stamp_ns());
}

void SegmenterNode::load_state() {
  const LoadedState loaded = state_file_->load();
  if (!loaded.error.empty()) {
    std::cerr << "[warn] segmenter: " << loaded.error << "; starting fresh\n";
    health_.record_error(loaded.error);
    return;
  }
  if (!loaded.data) {
    return;
  }
  try {
    const nlohmann::json& j = loaded.data->state;
    if (!j.is_object() || j.value("format", "") != "apo-segmenter/1") {
      throw std::invalid_argument("not a segmenter state (format apo-segmenter/1)");
    }
    const SegmenterState state = state_from_json(j.at("segmenter"));
    std::deque<CaptureCommand> pending;
    for (const nlohmann::json& c : j.at("pending_captures")) {
      const std::uint64_t segment = c.at("segment_id").get<std::uint64_t>();
      pending.push_back(
          {.purpose = segment == 0 ? CapturePurpose::kInitial : CapturePurpose::kPostSegment,
           .segment_id = segment});
    }
    const auto captures = j.at("capture_sequence").get<std::uint64_t>();
    const auto events = j.at("event_sequence").get<std::uint64_t>();
    segmenter_.restore(state);
    pending_captures_ = std::move(pending);
    capture_sequence_ = captures;
    event_sequence_ = events;
    std::cerr << "[info] segmenter: state restored from " << state_file_->path().string() << ": "
              << state.segments << " segments, "
              << (state.phase == SegmenterState::Phase::kIdle
                      ? std::string("between tasks")
                      : "inside segment " + std::to_string(state.segments))
              << ", " << capture_sequence_ << " capture requests sent, " << pending_captures_.size()
              << " to send\n";
  } catch (const std::exception& e) {
    const std::string error =
        "state file " + state_file_->path().string() + " ignored: " + e.what();
    std::cerr << "[warn] segmenter: " << error << "; starting fresh\n";
    health_.record_error(error);
  }
}

void SegmenterNode::save_state() {
  if (!state_file_) {
    return;
  }
  nlohmann::json pending = nlohmann::json::array();
  for (const CaptureCommand& c : pending_captures_) {
    pending.push_back({{"segment_id", c.segment_id}});
  }
  try {
    state_file_->save({{"format", "apo-segmenter/1"},
                       {"segmenter", state_to_json(segmenter_.snapshot())},
                       {"pending_captures", pending},
                       {"capture_sequence", capture_sequence_},
                       {"event_sequence", event_sequence_}});
  } catch (const std::exception& e) {
    std::cerr << "[warn] segmenter: " << e.what() << '\n';
    health_.record_error(e.what());
  }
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

void SegmenterNode::resend_to_new_readers() {
  eprosima::fastdds::dds::PublicationMatchedStatus status;
  capture_writer_.get().get_publication_matched_status(status);
  if (status.total_count <= readers_seen_) {
    return;
  }
  readers_seen_ = status.total_count;
  for (const msg::CaptureRequest& m : recent_requests_) {
    capture_writer_.write(m);
    recent_requests_.push_back(m);
    if (recent_requests_.size() > 2) {  // what apo/camera/range keeps
      recent_requests_.pop_front();
    }
    std::cerr << "[info] segmenter: capture request " << m.capture_id()
              << " sent again (a new reader of capture requests)\n";
  }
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
    recent_requests_.push_back(m);
    if (recent_requests_.size() > 2) {  // what apo/camera/range keeps
      recent_requests_.pop_front();
    }
    std::cerr << "[info] segmenter: capture request " << capture_sequence_ << " ("
              << (c.purpose == CapturePurpose::kInitial ? "initial" : "post segment") << " "
              << c.segment_id << ")\n";
  }
  save_state();
}

}  // namespace apo::segmenter
