#pragma once

// Conversions between the recognizer's core types and apo::msg (sensor.idl, world.idl). Messages
// reaching from_msg have passed msg::validate.

#include <cstdint>

#include "apo/common/world_model.hpp"
#include "apo/msg/types.hpp"
#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer {

/// The capture of a range image message (intrinsics, sensor pose, depth range, pixels).
DepthImage from_msg(const msg::RangeImage& m);

/// The world model message of `world`, recognized from capture `capture_id`; header.stamp_ns
/// and sequence_number are the caller's.
msg::WorldModel to_msg(const WorldModel& world, std::uint64_t capture_id);

}  // namespace apo::recognizer
