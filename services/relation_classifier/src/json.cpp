#include "apo/relation_classifier/json.hpp"

#include <string>
#include <vector>

namespace apo::relation_classifier {
namespace {

nlohmann::json vector_to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json vectors_to_json(const std::vector<Eigen::Vector3d>& vs) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& v : vs) {
    j.push_back(vector_to_json(v));
  }
  return j;
}

std::string letter(Relation relation) { return std::string(1, to_letter(relation)); }

}  // namespace

nlohmann::json dof_to_json(const Dof& dof) {
  return {dof.maintaining, dof.detaching, dof.constraining};
}

nlohmann::json region_to_json(const AdmissibleRegion& region) {
  return {{"maintaining", vectors_to_json(region.maintaining)},
          {"detaching", vectors_to_json(region.pure_detaching)},
          {"constraining", vectors_to_json(region.constraint)},
          {"empty", region.empty}};
}

nlohmann::json contact_to_json(const ContactPair& contact, const Polyhedron* manipulated,
                               const Polyhedron* environment) {
  nlohmann::json j = {{"manipulated_face", contact.manipulated_face},
                      {"environment_instance_id", contact.environment_instance_id},
                      {"environment_face", contact.environment_face},
                      {"normal_W", vector_to_json(contact.normal_W)},
                      {"overlap_area_m2", contact.overlap_area_m2}};
  const auto name = [](const Polyhedron* shape, int face) {
    return shape != nullptr && face >= 0 && face < static_cast<int>(shape->faces.size())
               ? shape->faces[static_cast<std::size_t>(face)].name
               : std::string();
  };
  if (manipulated != nullptr) {
    j["manipulated_face_name"] = name(manipulated, contact.manipulated_face);
  }
  if (environment != nullptr) {
    j["environment_face_name"] = name(environment, contact.environment_face);
  }
  return j;
}

nlohmann::json relation_state_to_json(const RelationState& state) {
  nlohmann::json contacts = nlohmann::json::array();
  for (const ContactPair& c : state.contacts) {
    contacts.push_back(contact_to_json(c));
  }
  return {{"relation", letter(state.relation)},
          {"dof", dof_to_json(state.dof)},
          {"contacts", std::move(contacts)},
          {"region", region_to_json(state.region)}};
}

nlohmann::json classification_to_json(const Classification& classification) {
  return {{"relation", letter(classification.relation)},
          {"dof", dof_to_json(classification.dof)},
          {"directions", vectors_to_json(classification.directions)},
          {"region", region_to_json(classification.region)}};
}

nlohmann::json path_step_to_json(const PathStep& step) {
  return {{"relation", letter(step.relation)},
          {"X_WO", pose_to_json(step.X_WO)},
          {"motion_W", vector_to_json(step.motion_W)}};
}

nlohmann::json transition_status_to_json(TransitionStatus status) {
  return status == TransitionStatus::kOk ? "ok" : "failed";
}

nlohmann::json face_contact_to_json(const FaceContact& contact) {
  return {{"face", contact.face},
          {"other_instance_id", contact.other_instance_id},
          {"other_face", contact.other_face}};
}

nlohmann::json corrected_object_to_json(const CorrectedObject& object) {
  nlohmann::json contacts = nlohmann::json::array();
  for (const FaceContact& c : object.contacts) {
    contacts.push_back(face_contact_to_json(c));
  }
  return {{"instance_id", object.instance_id},
          {"model_id", object.model_id},
          {"X_WO_observed", pose_to_json(object.X_WO_observed)},
          {"X_WO", pose_to_json(object.X_WO)},
          {"depends_on", object.depends_on},
          {"placed_in_segment", object.placed_in_segment},
          {"contacts", std::move(contacts)}};
}

nlohmann::json contact_repair_to_json(const ContactRepair& repair) {
  return {{"contact", contact_to_json(repair.contact)},
          {"added", repair.added},
          {"reason", repair.reason}};
}

nlohmann::json transition_to_json(const Transition& transition) {
  nlohmann::json path = nlohmann::json::array();
  for (const PathStep& s : transition.path) {
    path.push_back(path_step_to_json(s));
  }
  nlohmann::json world = nlohmann::json::array();
  for (const CorrectedObject& o : transition.world) {
    world.push_back(corrected_object_to_json(o));
  }
  nlohmann::json repairs = nlohmann::json::array();
  for (const ContactRepair& r : transition.repairs) {
    repairs.push_back(contact_repair_to_json(r));
  }
  return {{"status", transition_status_to_json(transition.status)},
          {"reason", transition.reason},
          {"manipulated_instance_id", transition.manipulated_instance_id},
          {"model_id", transition.model_id},
          {"X_WO_pre", pose_to_json(transition.X_WO_pre)},
          {"X_WO_post", pose_to_json(transition.X_WO_post)},
          {"pre_in_scene", transition.pre_in_scene},
          {"pre", relation_state_to_json(transition.pre)},
          {"post", relation_state_to_json(transition.post)},
          {"path", std::move(path)},
          {"world", std::move(world)},
          {"repairs", std::move(repairs)}};
}

}  // namespace apo::relation_classifier
