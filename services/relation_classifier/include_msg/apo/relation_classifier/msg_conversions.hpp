#pragma once

/// Conversions between the relation classifier's core types (transition.hpp) and apo::msg
/// (relation.idl): the one mapping of apo/relation/transition, shared by the classifier, which
/// writes the topic, and the planner and the executor, which read it (library
/// apo::relation_classifier_msg). Messages reaching from_msg have passed msg::validate.

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/relation_classifier/relation.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

msg::Relation to_msg(Relation relation);
Relation from_msg(msg::Relation relation);

msg::DofTriple to_msg(const Dof& dof);
Dof from_msg(const msg::DofTriple& dof);

msg::TransitionStatus to_msg(TransitionStatus status);
TransitionStatus from_msg(msg::TransitionStatus status);

/// @throws std::invalid_argument when a face index does not fit an int (as every from_msg
/// below that holds face indices).
msg::ContactPair to_msg(const ContactPair& contact);
ContactPair from_msg(const msg::ContactPair& contact);

/// AdmissibleRegion::empty is not on the wire: from_msg(RelationState) sets it from the relation
/// (only I is empty).
msg::AdmissibleRegion to_msg(const AdmissibleRegion& region);

msg::RelationState to_msg(const RelationState& state);
RelationState from_msg(const msg::RelationState& state);

msg::PathStep to_msg(const PathStep& step);
PathStep from_msg(const msg::PathStep& step);

msg::FaceContact to_msg(const FaceContact& contact);
FaceContact from_msg(const msg::FaceContact& contact);

msg::CorrectedObject to_msg(const CorrectedObject& object);
CorrectedObject from_msg(const msg::CorrectedObject& object);

/// A reason longer than the contract's limit is cut (ending in "...").
msg::ContactRepair to_msg(const ContactRepair& repair);
ContactRepair from_msg(const msg::ContactRepair& repair);

/// Sets segment_id on the key and the header, and header.frame_id "world"; header.stamp_ns and
/// sequence_number are the caller's. A reason longer than the contract's limit is cut (ending in
/// "...").
msg::RelationTransition to_msg(const Transition& transition, std::uint64_t segment_id);
Transition from_msg(const msg::RelationTransition& transition);

}  // namespace apo::relation_classifier
