#pragma once

// Conversions between the classifier's core types and apo::msg (relation.idl). Messages reaching
// from_msg have passed msg::validate.

#include <cstdint>

#include "apo/msg/types.hpp"
#include "apo/relation_classifier/relation.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

msg::Relation to_msg(Relation relation);
Relation from_msg(msg::Relation relation);

msg::DofTriple to_msg(const Dof& dof);
Dof from_msg(const msg::DofTriple& dof);

msg::ContactPair to_msg(const ContactPair& contact);
ContactPair from_msg(const msg::ContactPair& contact);

// AdmissibleRegion::empty is not on the wire: from_msg(RelationState) sets it from the relation
// (only I is empty).
msg::AdmissibleRegion to_msg(const AdmissibleRegion& region);

msg::RelationState to_msg(const RelationState& state);
RelationState from_msg(const msg::RelationState& state);

msg::PathStep to_msg(const PathStep& step);
PathStep from_msg(const msg::PathStep& step);

// Sets segment_id on the key and the header, and header.frame_id "world"; header.stamp_ns and
// sequence_number are the caller's.
msg::RelationTransition to_msg(const Transition& transition, std::uint64_t segment_id);
Transition from_msg(const msg::RelationTransition& transition);

}  // namespace apo::relation_classifier
