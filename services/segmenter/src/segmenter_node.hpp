#pragma once

// The DDS side of apo-segmenter: camera frames in (apo/camera/image), segment events out
// (apo/segment/event) and range capture requests out (apo/camera/capture_request). The
// segmentation is in the core.

#include <cstdint>
#include <deque>
#include <optional>

#include "apo/common/state_file.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/segmenter/segmenter.hpp"

namespace apo::segmenter {

class SegmenterNode : public dds::Node {
 public:
  // Parses ctx.config(); throws on bad parameters.
  explicit SegmenterNode(dds::ServiceContext& ctx);
  SegmenterNode(dds::ServiceContext& ctx, SegmenterParams params);

  const Segmenter& segmenter() const { return segmenter_; }

 private:
  void on_image(const msg::Image& image);
  void publish(const SegmentEvent& event);
  // Sends the queued capture requests once the range finder's reader is matched (a reliable
  // volatile request written before that would be lost).
  void flush_captures(std::uint64_t stamp_ns);
  // The state file ($STATE_DIRECTORY/segmenter.state): loaded at start, saved after every event
  // and capture request.
  void load_state();
  // A new reader of capture requests (a restarted range finder) gets the latest requests again,
  // with their ids and stamps: one it had not answered when it died is not lost, and one it had
  // answered gives the same image again.
  void resend_to_new_readers();
  void save_state();

  dds::Health& health_;
  Segmenter segmenter_;
  dds::Writer<msg::SegmentEvent> event_writer_;
  dds::Writer<msg::CaptureRequest> capture_writer_;
  dds::Reader<msg::Image> image_reader_;
  std::deque<CaptureCommand> pending_captures_;
  std::uint64_t event_sequence_ = 0;
  std::uint64_t capture_sequence_ = 0;
  std::optional<StateFile> state_file_;
  std::deque<msg::CaptureRequest> recent_requests_;
  int readers_seen_ = 0;
};

}  // namespace apo::segmenter
