#include "conversions.hpp"

#include <vector>

#include "apo/dds/conversions.hpp"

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
  return {.manipulated_face = static_cast<int>(contact.manipulated_face()),
          .environment_instance_id = contact.environment_instance_id(),
          .environment_face = static_cast<int>(contact.environment_face()),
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
  return t;
}

}  // namespace apo::relation_classifier
