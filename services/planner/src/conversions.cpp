#include "conversions.hpp"

#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "apo/dds/conversions.hpp"
#include "apo/msg/validate.hpp"

namespace apo::planner {
namespace {

using relation_classifier::AdmissibleRegion;
using relation_classifier::ContactPair;
using relation_classifier::Dof;
using relation_classifier::PathStep;
using relation_classifier::RelationState;
using relation_classifier::Transition;

std::vector<msg::Vector3> vectors_to_msg(const std::vector<Eigen::Vector3d>& vs) {
  std::vector<msg::Vector3> out;
  out.reserve(vs.size());
  for (const Eigen::Vector3d& v : vs) {
    out.push_back(dds::to_msg(v));
  }
  return out;
}

std::vector<Eigen::Vector3d> vectors_from_msg(const std::vector<msg::Vector3>& vs) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(vs.size());
  for (const msg::Vector3& v : vs) {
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

RelationState state_from_msg(const msg::RelationState& m) {
  RelationState s;
  s.relation = from_msg(m.relation());
  s.dof = Dof{m.dof().maintaining(), m.dof().detaching(), m.dof().constraining()};
  for (const msg::ContactPair& c : m.contacts()) {
    ContactPair pair;
    pair.manipulated_face = face_index(c.manipulated_face(), "manipulated_face");
    pair.environment_instance_id = c.environment_instance_id();
    pair.environment_face = face_index(c.environment_face(), "environment_face");
    pair.normal_W = dds::from_msg(c.normal_W());
    pair.overlap_area_m2 = c.overlap_area_m2();
    s.contacts.push_back(std::move(pair));
  }
  s.region.maintaining = vectors_from_msg(m.region().maintaining_W());
  s.region.pure_detaching = vectors_from_msg(m.region().detaching_W());
  s.region.constraint = vectors_from_msg(m.region().constraining_W());
  s.region.empty = s.relation == Relation::kI;
  return s;
}

msg::RelationState state_to_msg(const RelationState& s) {
  msg::RelationState m;
  m.relation(to_msg(s.relation));
  msg::DofTriple dof;
  dof.maintaining(static_cast<std::uint8_t>(s.dof.maintaining));
  dof.detaching(static_cast<std::uint8_t>(s.dof.detaching));
  dof.constraining(static_cast<std::uint8_t>(s.dof.constraining));
  m.dof(dof);
  for (const ContactPair& c : s.contacts) {
    msg::ContactPair pair;
    pair.manipulated_face(static_cast<std::uint32_t>(c.manipulated_face));
    pair.environment_instance_id(c.environment_instance_id);
    pair.environment_face(static_cast<std::uint32_t>(c.environment_face));
    pair.normal_W(dds::to_msg(c.normal_W));
    pair.overlap_area_m2(c.overlap_area_m2);
    m.contacts().push_back(std::move(pair));
  }
  m.region().maintaining_W(vectors_to_msg(s.region.maintaining));
  m.region().detaching_W(vectors_to_msg(s.region.pure_detaching));
  m.region().constraining_W(vectors_to_msg(s.region.constraint));
  return m;
}

msg::Header world_header(std::uint64_t segment_id) {
  msg::Header h;
  h.frame_id("world");
  h.segment_id(segment_id);
  return h;
}

}  // namespace

msg::Relation to_msg(Relation relation) { return static_cast<msg::Relation>(relation); }
Relation from_msg(msg::Relation relation) { return static_cast<Relation>(relation); }

msg::TaskModel to_msg(TaskModelKind kind) { return static_cast<msg::TaskModel>(kind); }
TaskModelKind from_msg(msg::TaskModel kind) { return static_cast<TaskModelKind>(kind); }

msg::MotionMacro to_msg(MotionMacro macro) { return static_cast<msg::MotionMacro>(macro); }
MotionMacro from_msg(msg::MotionMacro macro) { return static_cast<MotionMacro>(macro); }

msg::Grasp to_msg(const Grasp& grasp) {
  msg::Grasp m;
  m.grasp_id(grasp.id);
  m.X_OG(dds::to_msg(grasp.X_OG));
  m.opening_m(grasp.opening_m);
  return m;
}

Grasp from_msg(const msg::Grasp& grasp) {
  return Grasp{grasp.grasp_id(), dds::from_msg(grasp.X_OG()), grasp.opening_m()};
}

msg::PlanStep to_msg(const PlanStep& step) {
  msg::PlanStep m;
  m.index(static_cast<std::uint32_t>(step.index));
  m.task_model(to_msg(step.task_model));
  m.macro(to_msg(step.macro));
  m.from_relation(to_msg(step.from_relation));
  m.to_relation(to_msg(step.to_relation));
  m.entry_X_WO(dds::to_msg(step.entry_X_WO));
  m.approach_X_WO(dds::to_msg(step.approach_X_WO));
  m.goal_X_WO(dds::to_msg(step.goal_X_WO));
  m.approach_direction_W(dds::to_msg(step.approach_direction_W));
  for (const Pose& via : step.via_X_WO) {
    m.via_X_WO().push_back(dds::to_msg(via));
  }
  m.max_travel_m(step.max_travel_m);
  return m;
}

PlanStep from_msg(const msg::PlanStep& m) {
  PlanStep step;
  step.index = m.index();
  step.task_model = from_msg(m.task_model());
  step.macro = from_msg(m.macro());
  step.from_relation = from_msg(m.from_relation());
  step.to_relation = from_msg(m.to_relation());
  step.entry_X_WO = dds::from_msg(m.entry_X_WO());
  step.approach_X_WO = dds::from_msg(m.approach_X_WO());
  step.goal_X_WO = dds::from_msg(m.goal_X_WO());
  step.approach_direction_W = dds::from_msg(m.approach_direction_W());
  for (const msg::Pose& via : m.via_X_WO()) {
    step.via_X_WO.push_back(dds::from_msg(via));
  }
  step.max_travel_m = m.max_travel_m();
  return step;
}

msg::TaskPlan to_msg(const TaskPlan& plan, std::uint64_t segment_id) {
  msg::TaskPlan m;
  m.segment_id(segment_id);
  m.header(world_header(segment_id));
  m.status(plan.ok() ? msg::PLAN_OK : msg::PLAN_FAILED);
  std::string reason = plan.reason;
  if (reason.size() > msg::Limits::kMaxTextLength) {
    reason.resize(msg::Limits::kMaxTextLength - 3);
    reason += "...";
  }
  m.reason(reason);
  m.manipulated_instance_id(plan.manipulated_instance_id);
  m.model_id(plan.model_id);
  m.goal_relation(to_msg(plan.goal_relation));
  m.grasp(to_msg(plan.grasp));
  for (const PlanStep& step : plan.steps) {
    m.steps().push_back(to_msg(step));
  }
  return m;
}

TaskPlan from_msg(const msg::TaskPlan& m) {
  TaskPlan plan;
  plan.status = m.status() == msg::PLAN_OK ? PlanStatus::kOk : PlanStatus::kFailed;
  plan.reason = m.reason();
  plan.manipulated_instance_id = m.manipulated_instance_id();
  plan.model_id = m.model_id();
  plan.goal_relation = from_msg(m.goal_relation());
  plan.grasp = from_msg(m.grasp());
  for (const msg::PlanStep& step : m.steps()) {
    plan.steps.push_back(from_msg(step));
  }
  return plan;
}

Transition from_msg(const msg::RelationTransition& m) {
  Transition t;
  t.manipulated_instance_id = m.manipulated_instance_id();
  t.model_id = m.model_id();
  t.X_WO_pre = dds::from_msg(m.X_WO_pre());
  t.X_WO_post = dds::from_msg(m.X_WO_post());
  t.pre_in_scene = m.pre_in_scene();
  t.pre = state_from_msg(m.pre());
  t.post = state_from_msg(m.post());
  for (const msg::PathStep& s : m.path()) {
    t.path.push_back(
        PathStep{from_msg(s.relation()), dds::from_msg(s.X_WO()), dds::from_msg(s.motion_W())});
  }
  return t;
}

msg::RelationTransition to_msg(const Transition& t, std::uint64_t segment_id) {
  msg::RelationTransition m;
  m.segment_id(segment_id);
  m.header(world_header(segment_id));
  m.manipulated_instance_id(t.manipulated_instance_id);
  m.model_id(t.model_id);
  m.X_WO_pre(dds::to_msg(t.X_WO_pre));
  m.X_WO_post(dds::to_msg(t.X_WO_post));
  m.pre_in_scene(t.pre_in_scene);
  m.pre(state_to_msg(t.pre));
  m.post(state_to_msg(t.post));
  for (const PathStep& s : t.path) {
    msg::PathStep step;
    step.relation(to_msg(s.relation));
    step.X_WO(dds::to_msg(s.X_WO));
    step.motion_W(dds::to_msg(s.motion_W));
    m.path().push_back(std::move(step));
  }
  return m;
}

}  // namespace apo::planner
