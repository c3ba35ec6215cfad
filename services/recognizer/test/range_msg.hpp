#pragma once

// Range image messages of test captures.

#include <cstdint>

#include "apo/dds/conversions.hpp"
#include "apo/msg/types.hpp"
#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer::testing {

inline msg::RangeImage range_msg(const DepthImage& d, msg::CapturePurpose purpose,
                                 std::uint64_t segment_id, std::uint64_t capture_id) {
  msg::RangeImage m;
  m.header().stamp_ns(1000 + capture_id);
  m.header().sequence_number(capture_id);
  m.header().frame_id("sensor");
  m.header().segment_id(segment_id);
  m.capture_id(capture_id);
  m.purpose(purpose);
  m.intrinsics().width(static_cast<std::uint32_t>(d.intrinsics.width));
  m.intrinsics().height(static_cast<std::uint32_t>(d.intrinsics.height));
  m.intrinsics().fx(d.intrinsics.fx);
  m.intrinsics().fy(d.intrinsics.fy);
  m.intrinsics().cx(d.intrinsics.cx);
  m.intrinsics().cy(d.intrinsics.cy);
  m.X_WS(dds::to_msg(d.X_WS));
  m.min_depth_m(d.min_depth_m);
  m.max_depth_m(d.max_depth_m);
  m.depth_m(d.depth_m);
  return m;
}

}  // namespace apo::recognizer::testing
