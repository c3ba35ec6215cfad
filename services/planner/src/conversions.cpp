#include "conversions.hpp"

#include <string>

#include "apo/dds/conversions.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"

namespace apo::planner {
namespace {

msg::Header world_header(std::uint64_t segment_id) {
  msg::Header h;
  h.frame_id("world");
  h.segment_id(segment_id);
  return h;
}

}  // namespace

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
  m.from_relation(relation_classifier::to_msg(step.from_relation));
  m.to_relation(relation_classifier::to_msg(step.to_relation));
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
  step.from_relation = relation_classifier::from_msg(m.from_relation());
  step.to_relation = relation_classifier::from_msg(m.to_relation());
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
  m.goal_relation(relation_classifier::to_msg(plan.goal_relation));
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
  plan.goal_relation = relation_classifier::from_msg(m.goal_relation());
  // msg::validate checks the grasp of a successful plan only: a failed plan's means nothing and
  // may be anything, e.g. a zero quaternion (found by tests/fuzz: fuzz_cdr).
  if (m.status() == msg::PLAN_OK) {
    plan.grasp = from_msg(m.grasp());
  }
  for (const msg::PlanStep& step : m.steps()) {
    plan.steps.push_back(from_msg(step));
  }
  return plan;
}

}  // namespace apo::planner
