#include "apo/executor/executor.hpp"

#include <cstdio>
#include <exception>
#include <memory>
#include <utility>

#include "apo/planner/task_model.hpp"
#include "apo/relation_classifier/identification.hpp"
#include "plan_check.hpp"
#include "plan_run.hpp"

namespace apo::executor {
namespace {

using relation_classifier::to_letter;

std::string step_label(const planner::PlanStep& step) {
  return "step " + std::to_string(step.index) + " (" +
         std::string(planner::to_string(step.task_model)) + ", " +
         std::string(planner::to_string(step.macro)) + ")";
}

std::string mm(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f mm", metres * 1e3);
  return text;
}

std::string deg(double radians) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f deg", radians * 180.0 / 3.14159265358979323846);
  return text;
}

void append(std::string& text, const std::string& more) {
  text += (text.empty() ? "" : "; ") + more;
}

}  // namespace

Executor::Executor(ModelLibrary models, Workcell workcell, ExecutorParams params)
    : shapes_(std::move(models)), workcell_(std::move(workcell)), params_(params) {}

std::optional<std::string> Executor::check_plan(
    const planner::TaskPlan& plan, const WorldModel& pre_world,
    const std::optional<Observation>& observation) const {
  PreparedPlan prepared = prepare_plan(plan, pre_world, observation, models(), workcell_, params_);
  if (prepared.rejection.empty()) {
    return std::nullopt;
  }
  return std::move(prepared.rejection);
}

ExecutionReport Executor::execute(const planner::TaskPlan& plan, const WorldModel& pre_world,
                                  const std::optional<Observation>& observation) const {
  ExecutionReport report;
  const std::string& id = plan.manipulated_instance_id;
  report.manipulated_instance_id = id;
  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    report.steps.push_back(StepReport{.index = i});
  }
  report.expected_relation = observation ? observation->relation : plan.goal_relation;
  report.achieved = relation_classifier::relation_state({}, params_.identification.classifier);
  report.post_world = pre_world;
  if (const ObjectInstance* o = pre_world.find(id); o != nullptr && is_finite(o->X_WO)) {
    report.final_X_WO = o->X_WO;
  }

  const PreparedPlan prepared =
      prepare_plan(plan, pre_world, observation, models(), workcell_, params_);
  if (!prepared.rejection.empty()) {
    report.verdict = Verdict::kRejected;
    report.reason = prepared.rejection;
    return report;
  }
  report.final_X_WO = prepared.X_WO_start;

  std::unique_ptr<PlanRun> run;
  try {
    run = std::make_unique<PlanRun>(params_, shapes_, prepared.environment, id, *prepared.model,
                                    prepared.X_WO_start, plan.steps.front().entry_X_WO,
                                    prepared.grasp, workcell_.gripper);
  } catch (const std::exception& e) {
    report.verdict = Verdict::kRejected;
    report.reason = std::string("cannot simulate the scene: ") + e.what();
    return report;
  }

  std::string failure;
  try {
    for (std::size_t i = 0; i < plan.steps.size(); ++i) {
      StepReport& step = report.steps[i];
      if (!run->run_step(plan.steps[i], i == 0, i + 1 == plan.steps.size(), step)) {
        failure = step_label(plan.steps[i]) + ": " + step.reason;
        break;
      }
    }
  } catch (const std::exception& e) {
    failure = std::string("the simulation failed: ") + e.what();
  }
  report.final_X_WO = run->object_pose();
  report.simulated_s = run->time_s();

  // Verification: the world as the simulation left it, classified like an observed one.
  WorldModel& post = report.post_world;
  post.phase = WorldPhase::kPost;
  post.manipulated_instance_id = id;
  post.objects = prepared.environment;
  post.objects.push_back({id, prepared.model->id, report.final_X_WO, 0.0, 1.0, false});
  const Pose goal = observation ? observation->X_WO_post : plan.steps.back().goal_X_WO;
  report.error = pose_error(report.final_X_WO, goal, prepared.model->symmetries);

  std::string problems = failure;
  try {
    const relation_classifier::Scene scene =
        relation_classifier::make_scene(post, id, shapes_, "simulated post world");
    report.achieved = relation_classifier::identify_relation(scene, params_.identification);
  } catch (const std::exception& e) {
    if (failure.empty()) {
      append(problems, std::string("the final configuration cannot be classified: ") + e.what());
    }
  }
  if (failure.empty()) {
    if (report.achieved.relation != report.expected_relation) {
      append(problems, std::string("achieved relation ") + to_letter(report.achieved.relation) +
                           ", observed " + to_letter(report.expected_relation));
    }
    if (report.error.translation_m > params_.position_tolerance_m) {
      append(problems, "the final position is " + mm(report.error.translation_m) +
                           " from the observed goal (tolerance " +
                           mm(params_.position_tolerance_m) + ")");
    }
    if (report.error.rotation_rad > params_.orientation_tolerance_rad) {
      append(problems, "the final orientation is " + deg(report.error.rotation_rad) +
                           " from the observed goal (tolerance " +
                           deg(params_.orientation_tolerance_rad) + ")");
    }
  }
  report.verdict = problems.empty() ? Verdict::kVerified : Verdict::kFailed;
  report.reason = problems;
  return report;
}

}  // namespace apo::executor
