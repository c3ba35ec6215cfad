#pragma once

/// Conversions between the IDL types and apo_common's plain types that several services share
/// (poses, vectors, world models). Service-specific conversions live in each service's
/// src/conversions.{hpp,cpp}. Messages reaching these functions have passed msg::validate.

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/common/world_model.hpp"
#include "apo/msg/types.hpp"

namespace apo::dds {

msg::Vector3 to_msg(const Eigen::Vector3d& v);
Eigen::Vector3d from_msg(const msg::Vector3& v);

msg::Pose to_msg(const Pose& X);
/// The quaternion is normalized (validated messages are unit within 1e-3).
Pose from_msg(const msg::Pose& X);

msg::WorldPhase to_msg(WorldPhase phase);
WorldPhase from_msg(msg::WorldPhase phase);

/// header.stamp_ns and sequence_number are the caller's; segment_id, phase and key are set.
msg::WorldModel to_msg(const WorldModel& world);
WorldModel from_msg(const msg::WorldModel& world);

}  // namespace apo::dds
