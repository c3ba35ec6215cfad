#pragma once

/// Conversions between the IDL types and apo_common's plain types that several services share
/// (poses, vectors, world models). Service-specific conversions live in each service's
/// src/conversions.{hpp,cpp}. Messages reaching these functions have passed msg::validate.

#include <optional>
#include <string>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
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

/// The first model id a sample names that `models` does not hold, said as "unknown model 'ID'
/// (FIELD)"; nullopt when every one is known. Empty ids (a failed transition or plan may not know
/// its object) are not model ids. A stage drops and counts such a sample at once rather than hold
/// it for a join it can never complete.
std::optional<std::string> unknown_model(const msg::RelationTransition& t,
                                         const ModelLibrary& models);
std::optional<std::string> unknown_model(const msg::TaskPlan& plan, const ModelLibrary& models);

}  // namespace apo::dds
