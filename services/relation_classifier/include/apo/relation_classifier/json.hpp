#pragma once

/// JSON forms of the classifier's results, as `apo classify` prints them (README.md documents
/// them). Vectors are [x, y, z]; poses use apo_common's pose JSON; relations are letters.

#include <span>

#include <nlohmann/json.hpp>

#include "apo/common/polyhedron.hpp"
#include "apo/relation_classifier/relation.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

/// [maintaining, detaching, constraining].
nlohmann::json dof_to_json(const Dof& dof);

/// {"maintaining": [...], "detaching": [...], "constraining": [...], "empty": bool}.
nlohmann::json region_to_json(const AdmissibleRegion& region);

/// {"manipulated_face", "environment_instance_id", "environment_face", "normal_W",
/// "overlap_area_m2"}, plus "manipulated_face_name" / "environment_face_name" when the shapes
/// are given.
nlohmann::json contact_to_json(const ContactPair& contact, const Polyhedron* manipulated = nullptr,
                               const Polyhedron* environment = nullptr);

/// {"relation": "E", "dof": [1, 0, 2], "contacts": [...], "region": {...}}.
nlohmann::json relation_state_to_json(const RelationState& state);

/// {"relation", "dof", "directions", "region"} of a classification of bare normals.
nlohmann::json classification_to_json(const Classification& classification);

/// {"relation": "S", "X_WO": pose, "motion_W": [x, y, z]}.
nlohmann::json path_step_to_json(const PathStep& step);

/// "ok" or "failed".
nlohmann::json transition_status_to_json(TransitionStatus status);

/// {"face", "other_instance_id", "other_face"}.
nlohmann::json face_contact_to_json(const FaceContact& contact);

/// {"instance_id", "model_id", "X_WO_observed": pose, "X_WO": pose, "depends_on",
/// "placed_in_segment", "contacts": [face contact, ...]}.
nlohmann::json corrected_object_to_json(const CorrectedObject& object);

/// {"contact": contact, "added": bool, "reason"}.
nlohmann::json contact_repair_to_json(const ContactRepair& repair);

/// Every field of the transition: {"status": "ok" | "failed", "reason", "manipulated_instance_id",
/// "model_id", "X_WO_pre", "X_WO_post", "pre_in_scene", "pre": state, "post": state,
/// "path": [step, ...], "world": [corrected object, ...], "repairs": [repair, ...]}.
nlohmann::json transition_to_json(const Transition& transition);

}  // namespace apo::relation_classifier
