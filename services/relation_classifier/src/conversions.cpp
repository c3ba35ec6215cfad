#include "apo/dds/conversions.hpp"

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"

namespace apo::relation_classifier {
namespace {

std::vector<msg::Vector3> to_msg(const std::vector<Eigen::Vector3d>& vs) {
  std::vector<msg::Vector3> out;
  out.reserve(vs.size());
  for (const auto& v : vs) {
    out.push_back(dds::to_msg(v));
  }
  return out;
}

std::vector<Eigen::Vector3d> from_msg(const std::vector<msg::Vector3>& vs) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(vs.size());
  for (const auto& v : vs) {
    out.push_back(dds::from_msg(v));
  }
  return out;
}

int face_index(std::uint32_t index, const char* what) {
  if (index > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument(std::string(what) + " " + std::to_string(index) +
                                " is out of range");
  }
  return static_cast<int>(index);
}

std::string bounded(std::string text) {
  if (text.size() > msg::Limits::kMaxTextLength) {
    text.resize(msg::Limits::kMaxTextLength - 3);
    text += "...";
  }
  return text;
}

}  // namespace

msg::Relation to_msg(Relation relation) { return static_cast<msg::Relation>(relation); }

Relation from_msg(msg::Relation relation) { return static_cast<Relation>(relation); }

msg::DofTriple to_msg(const Dof& dof) {
  msg::DofTriple m;
  m.maintaining(static_cast<std::uint8_t>(dof.maintaining));
  m.detaching(static_cast<std::uint8_t>(dof.detaching));
  m.constraining(static_cast<std::uint8_t>(dof.constraining));
  return m;
}

Dof from_msg(const msg::DofTriple& dof) {
  return {.maintaining = dof.maintaining(),
          .detaching = dof.detaching(),
          .constraining = dof.constraining()};
}

msg::TransitionStatus to_msg(TransitionStatus status) {
  return status == TransitionStatus::kOk ? msg::TRANSITION_OK : msg::TRANSITION_FAILED;
}

TransitionStatus from_msg(msg::TransitionStatus status) {
  return status == msg::TRANSITION_OK ? TransitionStatus::kOk : TransitionStatus::kFailed;
}

msg::ContactPair to_msg(const ContactPair& contact) {
  msg::ContactPair m;
  m.manipulated_face(static_cast<std::uint32_t>(contact.manipulated_face));
  m.environment_instance_id(contact.environment_instance_id);
  m.environment_face(static_cast<std::uint32_t>(contact.environment_face));
  m.normal_W(dds::to_msg(contact.normal_W));
  m.overlap_area_m2(contact.overlap_area_m2);
  return m;
}

ContactPair from_msg(const msg::ContactPair& contact) {
  return {.manipulated_face = face_index(contact.manipulated_face(), "manipulated_face"),
          .environment_instance_id = contact.environment_instance_id(),
          .environment_face = face_index(contact.environment_face(), "environment_face"),
          .normal_W = dds::from_msg(contact.normal_W()),
          .overlap_area_m2 = contact.overlap_area_m2()};
}

msg::AdmissibleRegion to_msg(const AdmissibleRegion& region) {
  msg::AdmissibleRegion m;
  m.maintaining_W(to_msg(region.maintaining));
  m.detaching_W(to_msg(region.pure_detaching));
  m.constraining_W(to_msg(region.constraint));
  return m;
}

msg::RelationState to_msg(const RelationState& state) {
  msg::RelationState m;
  m.relation(to_msg(state.relation));
  m.dof(to_msg(state.dof));
  for (const ContactPair& c : state.contacts) {
    m.contacts().push_back(to_msg(c));
  }
  m.region(to_msg(state.region));
  return m;
}

RelationState from_msg(const msg::RelationState& state) {
  RelationState s;
  s.relation = from_msg(state.relation());
  s.dof = from_msg(state.dof());
  for (const msg::ContactPair& c : state.contacts()) {
    s.contacts.push_back(from_msg(c));
  }
  s.region.maintaining = from_msg(state.region().maintaining_W());
  s.region.pure_detaching = from_msg(state.region().detaching_W());
  s.region.constraint = from_msg(state.region().constraining_W());
  s.region.empty = s.relation == Relation::kI;
  return s;
}

msg::PathStep to_msg(const PathStep& step) {
  msg::PathStep m;
  m.relation(to_msg(step.relation));
  m.X_WO(dds::to_msg(step.X_WO));
  m.motion_W(dds::to_msg(step.motion_W));
  return m;
}

PathStep from_msg(const msg::PathStep& step) {
  return {.relation = from_msg(step.relation()),
          .X_WO = dds::from_msg(step.X_WO()),
          .motion_W = dds::from_msg(step.motion_W())};
}

msg::FaceContact to_msg(const FaceContact& contact) {
  msg::FaceContact m;
  m.face(static_cast<std::uint32_t>(contact.face));
  m.other_instance_id(contact.other_instance_id);
  m.other_face(static_cast<std::uint32_t>(contact.other_face));
  return m;
}

FaceContact from_msg(const msg::FaceContact& contact) {
  return {.face = face_index(contact.face(), "face"),
          .other_instance_id = contact.other_instance_id(),
          .other_face = face_index(contact.other_face(), "other_face")};
}

msg::CorrectedObject to_msg(const CorrectedObject& object) {
  msg::CorrectedObject m;
  m.instance_id(object.instance_id);
  m.model_id(object.model_id);
  m.X_WO_observed(dds::to_msg(object.X_WO_observed));
  m.X_WO(dds::to_msg(object.X_WO));
  m.depends_on(object.depends_on);
  m.placed_in_segment(object.placed_in_segment);
  for (const FaceContact& c : object.contacts) {
    m.contacts().push_back(to_msg(c));
  }
  return m;
}

CorrectedObject from_msg(const msg::CorrectedObject& object) {
  CorrectedObject o;
  o.instance_id = object.instance_id();
  o.model_id = object.model_id();
  o.X_WO_observed = dds::from_msg(object.X_WO_observed());
  o.X_WO = dds::from_msg(object.X_WO());
  o.depends_on = object.depends_on();
  o.placed_in_segment = object.placed_in_segment();
  for (const msg::FaceContact& c : object.contacts()) {
    o.contacts.push_back(from_msg(c));
  }
  return o;
}

msg::ContactRepair to_msg(const ContactRepair& repair) {
  msg::ContactRepair m;
  m.contact(to_msg(repair.contact));
  m.added(repair.added);
  m.reason(bounded(repair.reason));
  return m;
}

ContactRepair from_msg(const msg::ContactRepair& repair) {
  return {
      .contact = from_msg(repair.contact()), .added = repair.added(), .reason = repair.reason()};
}

msg::RelationTransition to_msg(const Transition& transition, std::uint64_t segment_id) {
  msg::RelationTransition m;
  m.segment_id(segment_id);
  m.header().segment_id(segment_id);
  m.header().frame_id("world");
  m.manipulated_instance_id(transition.manipulated_instance_id);
  m.model_id(transition.model_id);
  m.X_WO_pre(dds::to_msg(transition.X_WO_pre));
  m.X_WO_post(dds::to_msg(transition.X_WO_post));
  m.pre_in_scene(transition.pre_in_scene);
  m.pre(to_msg(transition.pre));
  m.post(to_msg(transition.post));
  for (const PathStep& s : transition.path) {
    m.path().push_back(to_msg(s));
  }
  m.status(to_msg(transition.status));
  m.reason(bounded(transition.reason));
  for (const CorrectedObject& o : transition.world) {
    m.world().push_back(to_msg(o));
  }
  for (const ContactRepair& r : transition.repairs) {
    m.repairs().push_back(to_msg(r));
  }
  return m;
}

Transition from_msg(const msg::RelationTransition& transition) {
  Transition t;
  t.manipulated_instance_id = transition.manipulated_instance_id();
  t.model_id = transition.model_id();
  t.X_WO_pre = dds::from_msg(transition.X_WO_pre());
  t.X_WO_post = dds::from_msg(transition.X_WO_post());
  t.pre_in_scene = transition.pre_in_scene();
  t.pre = from_msg(transition.pre());
  t.post = from_msg(transition.post());
  for (const msg::PathStep& s : transition.path()) {
    t.path.push_back(from_msg(s));
  }
  t.status = from_msg(transition.status());
  t.reason = transition.reason();
  for (const msg::CorrectedObject& o : transition.world()) {
    t.world.push_back(from_msg(o));
  }
  for (const msg::ContactRepair& r : transition.repairs()) {
    t.repairs.push_back(from_msg(r));
  }
  return t;
}

}  // namespace apo::relation_classifier
