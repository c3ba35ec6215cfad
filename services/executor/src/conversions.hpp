#pragma once

// Conversions between the executor's core types and apo::msg: plans (plan.idl) and transitions
// (relation.idl) in, execution results (execution.idl) out. Messages reaching the from_msg
// functions have passed msg::validate.

#include <cstdint>

#include "apo/executor/execution.hpp"
#include "apo/msg/types.hpp"
#include "apo/planner/plan.hpp"

namespace apo::executor {

// The plan as the planner's core type; the failure kind and the rejected grasps are not on the
// wire (a failed plan's reason says them).
planner::TaskPlan plan_from_msg(const msg::TaskPlan& plan);
// For tests and tools: the inverse of plan_from_msg; segment_id on the key and the header,
// frame "world".
msg::TaskPlan plan_to_msg(const planner::TaskPlan& plan, std::uint64_t segment_id);

// What the transition says the task achieved: observation_of the transition as
// apo::relation_classifier_msg converts it. Throws std::invalid_argument when a face index does
// not fit an int.
Observation observation_from_msg(const msg::RelationTransition& transition);

// Sets segment_id on the key and the header and header.frame_id "world"; header.stamp_ns and
// sequence_number are the caller's. Reasons longer than the contract's limit are cut (ending in
// "..."), as are more steps or contact events than it allows.
msg::ExecutionResult to_msg(const ExecutionReport& report, std::uint64_t segment_id);

}  // namespace apo::executor
