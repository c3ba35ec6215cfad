#include "conversions.hpp"

#include <string>
#include <utility>

#include "apo/dds/conversions.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"

namespace apo::executor {
namespace {

msg::Header world_header(std::uint64_t segment_id) {
  msg::Header h;
  h.frame_id("world");
  h.segment_id(segment_id);
  return h;
}

std::string bounded(std::string text) {
  if (text.size() > msg::Limits::kMaxTextLength) {
    text.resize(msg::Limits::kMaxTextLength - 3);
    text += "...";
  }
  return text;
}

msg::Relation relation_to_msg(Relation r) { return relation_classifier::to_msg(r); }
Relation relation_from_msg(msg::Relation r) { return relation_classifier::from_msg(r); }

msg::StepStatus to_msg(StepStatus status) {
  switch (status) {
    case StepStatus::kSucceeded:
      return msg::STEP_SUCCEEDED;
    case StepStatus::kFailed:
      return msg::STEP_FAILED;
    case StepStatus::kNotRun:
      break;
  }
  return msg::STEP_NOT_RUN;
}

msg::Verdict to_msg(Verdict verdict) {
  switch (verdict) {
    case Verdict::kVerified:
      return msg::VERDICT_VERIFIED;
    case Verdict::kFailed:
      return msg::VERDICT_FAILED;
    case Verdict::kRejected:
      break;
  }
  return msg::VERDICT_REJECTED;
}

}  // namespace

planner::TaskPlan plan_from_msg(const msg::TaskPlan& m) {
  planner::TaskPlan plan;
  plan.status =
      m.status() == msg::PLAN_OK ? planner::PlanStatus::kOk : planner::PlanStatus::kFailed;
  plan.reason = m.reason();
  plan.manipulated_instance_id = m.manipulated_instance_id();
  plan.model_id = m.model_id();
  plan.goal_relation = relation_from_msg(m.goal_relation());
  // msg::validate checks the grasp of a successful plan only: a failed plan's means nothing and
  // may be anything, e.g. a zero quaternion (found by tests/fuzz: fuzz_cdr).
  if (m.status() == msg::PLAN_OK) {
    plan.grasp =
        Grasp{m.grasp().grasp_id(), dds::from_msg(m.grasp().X_OG()), m.grasp().opening_m()};
  }
  for (const msg::PlanStep& s : m.steps()) {
    planner::PlanStep step;
    step.index = s.index();
    step.task_model = static_cast<planner::TaskModelKind>(s.task_model());
    step.macro = static_cast<planner::MotionMacro>(s.macro());
    step.from_relation = relation_from_msg(s.from_relation());
    step.to_relation = relation_from_msg(s.to_relation());
    step.entry_X_WO = dds::from_msg(s.entry_X_WO());
    step.approach_X_WO = dds::from_msg(s.approach_X_WO());
    step.goal_X_WO = dds::from_msg(s.goal_X_WO());
    step.approach_direction_W = dds::from_msg(s.approach_direction_W());
    for (const msg::Pose& via : s.via_X_WO()) {
      step.via_X_WO.push_back(dds::from_msg(via));
    }
    step.max_travel_m = s.max_travel_m();
    plan.steps.push_back(std::move(step));
  }
  return plan;
}

msg::TaskPlan plan_to_msg(const planner::TaskPlan& plan, std::uint64_t segment_id) {
  msg::TaskPlan m;
  m.segment_id(segment_id);
  m.header(world_header(segment_id));
  m.status(plan.ok() ? msg::PLAN_OK : msg::PLAN_FAILED);
  m.reason(bounded(plan.reason));
  m.manipulated_instance_id(plan.manipulated_instance_id);
  m.model_id(plan.model_id);
  m.goal_relation(relation_to_msg(plan.goal_relation));
  m.grasp().grasp_id(plan.grasp.id);
  m.grasp().X_OG(dds::to_msg(plan.grasp.X_OG));
  m.grasp().opening_m(plan.grasp.opening_m);
  for (const planner::PlanStep& step : plan.steps) {
    msg::PlanStep s;
    s.index(static_cast<std::uint32_t>(step.index));
    s.task_model(static_cast<msg::TaskModel>(step.task_model));
    s.macro(static_cast<msg::MotionMacro>(step.macro));
    s.from_relation(relation_to_msg(step.from_relation));
    s.to_relation(relation_to_msg(step.to_relation));
    s.entry_X_WO(dds::to_msg(step.entry_X_WO));
    s.approach_X_WO(dds::to_msg(step.approach_X_WO));
    s.goal_X_WO(dds::to_msg(step.goal_X_WO));
    s.approach_direction_W(dds::to_msg(step.approach_direction_W));
    for (const Pose& via : step.via_X_WO) {
      s.via_X_WO().push_back(dds::to_msg(via));
    }
    s.max_travel_m(step.max_travel_m);
    m.steps().push_back(std::move(s));
  }
  return m;
}

Observation observation_from_msg(const msg::RelationTransition& m) {
  return observation_of(relation_classifier::from_msg(m));
}

msg::ExecutionResult to_msg(const ExecutionReport& report, std::uint64_t segment_id) {
  msg::ExecutionResult m;
  m.segment_id(segment_id);
  m.header(world_header(segment_id));
  m.manipulated_instance_id(report.manipulated_instance_id);
  for (const StepReport& step : report.steps) {
    if (m.steps().size() >= msg::Limits::kMaxPlanSteps) {
      break;
    }
    msg::StepResult s;
    s.index(static_cast<std::uint32_t>(step.index));
    s.status(to_msg(step.status));
    s.reason(bounded(step.reason));
    s.duration_s(step.duration_s);
    for (const ContactEvent& e : step.contacts) {
      if (s.contacts().size() >= msg::Limits::kMaxContactEvents) {
        break;
      }
      msg::ContactEvent event;
      event.time_s(e.time_s);
      event.other_instance_id(e.other_instance_id);
      event.normal_W(dds::to_msg(e.normal_W));
      event.began(e.began);
      s.contacts().push_back(std::move(event));
    }
    m.steps().push_back(std::move(s));
  }
  m.expected_relation(relation_to_msg(report.expected_relation));
  m.achieved_relation(relation_to_msg(report.achieved.relation));
  msg::DofTriple dof;
  dof.maintaining(static_cast<std::uint8_t>(report.achieved.dof.maintaining));
  dof.detaching(static_cast<std::uint8_t>(report.achieved.dof.detaching));
  dof.constraining(static_cast<std::uint8_t>(report.achieved.dof.constraining));
  m.achieved_dof(dof);
  m.final_X_WO(dds::to_msg(report.final_X_WO));
  m.position_error_m(report.error.translation_m);
  m.orientation_error_rad(report.error.rotation_rad);
  m.verdict(to_msg(report.verdict));
  m.reason(bounded(report.reason));
  return m;
}

}  // namespace apo::executor
