#pragma once

// Conversions between the planner's core types and apo::msg (plan.idl). The input, relation.idl,
// converts with apo::relation_classifier_msg (apo/relation_classifier/msg_conversions.hpp).
// Messages reaching from_msg have passed msg::validate.

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/planner/plan.hpp"

namespace apo::planner {

msg::TaskModel to_msg(TaskModelKind kind);
TaskModelKind from_msg(msg::TaskModel kind);

msg::MotionMacro to_msg(MotionMacro macro);
MotionMacro from_msg(msg::MotionMacro macro);

msg::Grasp to_msg(const Grasp& grasp);
Grasp from_msg(const msg::Grasp& grasp);

msg::PlanStep to_msg(const PlanStep& step);
PlanStep from_msg(const msg::PlanStep& step);

// Sets segment_id on the key and the header and header.frame_id "world"; header.stamp_ns and
// sequence_number are the caller's. A reason longer than the contract's limit is cut (ending in
// "..."). The failure kind and the rejected grasps are not on the wire (the reason says them).
msg::TaskPlan to_msg(const TaskPlan& plan, std::uint64_t segment_id);
TaskPlan from_msg(const msg::TaskPlan& plan);

}  // namespace apo::planner
