#pragma once

// Conversions between apo-segmenter's core types and the IDL (apo/camera/image,
// apo/segment/event, apo/camera/capture_request).

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/segmenter/segmenter.hpp"

namespace apo::segmenter {

/// A view of a validated mono8 image (no copy: it lives as long as `m`'s data).
Frame frame_view(const msg::Image& m);

/// The event message; header.sequence_number is the caller's.
msg::SegmentEvent to_msg(const SegmentEvent& e);
SegmentEvent from_msg(const msg::SegmentEvent& m);

/// The request message; header stamp and sequence_number are the caller's.
msg::CaptureRequest to_msg(const CaptureCommand& c, std::uint64_t capture_id);

msg::SegmentEventKind to_msg(EventKind kind);
EventKind from_msg(msg::SegmentEventKind kind);

}  // namespace apo::segmenter
