#pragma once

// Conversions between apo-sensor-sim's core types and the IDL (apo/camera/*).

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/sensor_sim/range_renderer.hpp"

namespace apo::sensor_sim {

/// Fills `out` (header and echo fields are the caller's) with the image, intrinsics, sensor pose
/// and range of `image`, reusing out's depth storage.
void to_msg(const RangeImageData& image, msg::RangeImage& out);

/// The core type of a message (used by tests and tools; validated messages only).
RangeImageData from_msg(const msg::RangeImage& m);

/// Sizes `out` for a width x height mono8 frame with step = width (the data is left to the
/// renderer).
void prepare_image(msg::Image& out, int width, int height);

}  // namespace apo::sensor_sim
