#pragma once

// Conversions between the planner's core types and apo::msg (plan.idl; relation.idl for the
// input). Messages reaching from_msg have passed msg::validate.

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::planner {

msg::Relation to_msg(Relation relation);
Relation from_msg(msg::Relation relation);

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

// Throws std::invalid_argument when a face index does not fit an int.
relation_classifier::Transition from_msg(const msg::RelationTransition& transition);
// For tests and tools: the inverse of from_msg (regions as given, header as in to_msg(TaskPlan)).
msg::RelationTransition to_msg(const relation_classifier::Transition& transition,
                               std::uint64_t segment_id);

}  // namespace apo::planner
