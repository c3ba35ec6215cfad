#include "plan_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string_view>

#include "apo/planner/task_model.hpp"
#include "plan_run.hpp"

namespace apo::executor {
namespace {

using planner::MotionMacro;
using planner::PlanStep;
using relation_classifier::to_letter;

constexpr double kRigidTolerance = 1e-6;
// Configurations farther than this [m] from the world origin are not in any workcell.
constexpr double kWorkspaceRadius = 10.0;
constexpr double kUnitTolerance = 1e-3;

std::string metres(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.4g m", v);
  return text;
}

std::string distance_text(const PoseError& e) {
  char text[64];
  std::snprintf(text, sizeof text, "%.2f mm and %.2f deg", e.translation_m * 1e3,
                e.rotation_rad * 180.0 / 3.14159265358979323846);
  return text;
}

std::string step_label(const PlanStep& step, std::size_t position) {
  const auto kinds = planner::task_models().size();
  const auto kind = static_cast<std::size_t>(step.task_model);
  return "step " + std::to_string(position) +
         (kind < kinds ? " (" + std::string(planner::to_string(step.task_model)) + ")" : "");
}

bool far(const PoseError& e, double tolerance_m, double tolerance_rad) {
  return e.translation_m > tolerance_m || e.rotation_rad > tolerance_rad;
}

// Why `step` (at `position`) is malformed on its own, or "".
std::string check_step(const PlanStep& step, std::size_t position) {
  const std::string label = step_label(step, position);
  if (step.index != position) {
    return label + " has index " + std::to_string(step.index);
  }
  if (static_cast<std::size_t>(step.task_model) >= planner::task_models().size()) {
    return label + " has an unknown task model";
  }
  const std::pair<const Pose*, std::string_view> poses[] = {{&step.entry_X_WO, "entry_X_WO"},
                                                            {&step.approach_X_WO, "approach_X_WO"},
                                                            {&step.goal_X_WO, "goal_X_WO"}};
  const auto check_pose = [&](const Pose& X, const std::string& name) -> std::string {
    if (!is_rigid(X, kRigidTolerance)) {
      return label + ": " + name + " is not a finite rigid transform";
    }
    if (X.translation().norm() > kWorkspaceRadius) {
      return label + ": " + name + " is " + metres(X.translation().norm()) +
             " from the world origin, outside the workspace";
    }
    return "";
  };
  for (const auto& [X, name] : poses) {
    if (std::string why = check_pose(*X, std::string(name)); !why.empty()) {
      return why;
    }
  }
  for (std::size_t i = 0; i < step.via_X_WO.size(); ++i) {
    if (std::string why = check_pose(step.via_X_WO[i], "via_X_WO[" + std::to_string(i) + "]");
        !why.empty()) {
      return why;
    }
  }
  const Eigen::Vector3d& d = step.approach_direction_W;
  if (!d.allFinite()) {
    return label + ": the approach direction is not finite";
  }
  if (d.norm() != 0.0 && std::abs(d.norm() - 1.0) > kUnitTolerance) {
    return label + ": the approach direction is neither zero nor a unit vector";
  }
  if (!std::isfinite(step.max_travel_m) || step.max_travel_m < 0.0) {
    return label + ": max_travel_m is not a finite non-negative distance";
  }
  const planner::AbstractTaskModel& model = planner::task_model(step.task_model);
  if (step.macro != model.macro) {
    return label + ": the task model's macro is " + std::string(planner::to_string(model.macro)) +
           ", not " + std::string(planner::to_string(step.macro));
  }
  if (step.from_relation != model.from_relation || step.to_relation != model.to_relation) {
    return label + " goes from " + to_letter(step.from_relation) + " to " +
           to_letter(step.to_relation) + ", its task model from " + to_letter(model.from_relation) +
           " to " + to_letter(model.to_relation);
  }
  if (step.macro != MotionMacro::kMove && d.norm() == 0.0) {
    return label + ": " + std::string(planner::to_string(step.macro)) +
           " needs an approach direction";
  }
  return "";
}

PreparedPlan reject(std::string why) {
  PreparedPlan p;
  p.rejection = std::move(why);
  return p;
}

}  // namespace

PreparedPlan prepare_plan(const planner::TaskPlan& plan, const WorldModel& pre_world,
                          const std::optional<Observation>& observation, const ModelLibrary& models,
                          const Workcell& workcell, const ExecutorParams& params) {
  if (!plan.ok()) {
    return reject("no plan: " +
                  (plan.reason.empty() ? std::string("the plan failed") : plan.reason));
  }
  if (plan.steps.empty()) {
    return reject("the plan has no steps");
  }
  const std::string& id = plan.manipulated_instance_id;
  if (id.empty()) {
    return reject("the plan names no object");
  }
  if (observation && observation->manipulated_instance_id != id) {
    return reject("the plan moves " + id + " but the observed task moved " +
                  observation->manipulated_instance_id);
  }
  const ObjectModel* model = models.find(plan.model_id);
  if (model == nullptr) {
    return reject("unknown model '" + plan.model_id + "' of " + id);
  }
  const Grasp* candidate = model->find_grasp(plan.grasp.id);
  if (candidate == nullptr) {
    std::string known;
    for (const Grasp& g : model->grasps) {
      known += (known.empty() ? "" : ", ") + g.id;
    }
    return reject("unknown grasp '" + plan.grasp.id + "' of model '" + model->id +
                  "' (known: " + (known.empty() ? "none" : known) + ")");
  }
  if (!is_rigid(plan.grasp.X_OG, kRigidTolerance)) {
    return reject("grasp '" + plan.grasp.id + "': X_OG is not a finite rigid transform");
  }
  if (const PoseError e = pose_error(plan.grasp.X_OG, candidate->X_OG);
      far(e, params.chain_tolerance_m, params.chain_tolerance_rad)) {
    return reject("grasp '" + plan.grasp.id + "' is " + distance_text(e) +
                  " away from the model's candidate of that name");
  }
  const double opening = plan.grasp.opening_m;
  const double width = width_across_jaws(*model, *candidate);
  if (!std::isfinite(opening) || opening > workcell.gripper.max_opening_m) {
    return reject("grasp '" + plan.grasp.id + "' opens the jaws " + metres(opening) +
                  ", beyond the gripper's " + metres(workcell.gripper.max_opening_m));
  }
  if (opening < width) {
    return reject("grasp '" + plan.grasp.id + "' opens the jaws " + metres(opening) + ", but " +
                  id + " is " + metres(width) + " across them");
  }

  for (std::size_t i = 0; i < plan.steps.size(); ++i) {
    if (std::string why = check_step(plan.steps[i], i); !why.empty()) {
      return reject(why);
    }
    if (i == 0) {
      continue;
    }
    const PlanStep& step = plan.steps[i];
    const PlanStep& previous = plan.steps[i - 1];
    if (const PoseError e = pose_error(step.entry_X_WO, previous.goal_X_WO);
        far(e, params.chain_tolerance_m, params.chain_tolerance_rad)) {
      return reject("the steps do not chain: " + step_label(step, i) + " starts " +
                    distance_text(e) + " away from where " + step_label(previous, i - 1) + " ends");
    }
    if (step.from_relation != previous.to_relation) {
      return reject(std::string("the steps do not chain: ") + step_label(step, i) +
                    " starts in relation " + to_letter(step.from_relation) + " but " +
                    step_label(previous, i - 1) + " ends in " + to_letter(previous.to_relation));
    }
  }

  if (const std::vector<std::string> problems = pre_world.validate(models); !problems.empty()) {
    return reject("the pre world model is invalid: " + problems.front());
  }
  PreparedPlan prepared;
  prepared.model = model;
  prepared.grasp = *candidate;
  prepared.grasp.opening_m = opening;
  if (const ObjectInstance* o = pre_world.find(id)) {
    if (o->model_id != model->id) {
      return reject(id + " is a " + o->model_id + " in the pre world, the plan moves a " +
                    model->id);
    }
    prepared.X_WO_start = o->X_WO;
  } else if (observation && !observation->pre_in_scene) {
    prepared.X_WO_start = observation->X_WO_pre;
  } else {
    const auto start = std::find_if(workcell.start_objects.begin(), workcell.start_objects.end(),
                                    [&](const PlacedObject& o) { return o.instance_id == id; });
    if (start == workcell.start_objects.end()) {
      return reject(id + " is neither in the pre world nor a start object of the workcell");
    }
    prepared.X_WO_start = start->X_WO;
  }
  if (const PoseError e = pose_error(plan.steps.front().entry_X_WO, prepared.X_WO_start);
      far(e, params.start_tolerance_m, params.start_tolerance_rad)) {
    return reject(step_label(plan.steps.front(), 0) + " starts " + distance_text(e) +
                  " away from where " + id + " is");
  }

  for (const ObjectInstance& o : pre_world.objects) {
    if (o.instance_id != id) {
      prepared.environment.push_back(o);
    }
  }
  for (const PlacedObject& f : workcell.fixed_objects) {
    if (f.instance_id != id && pre_world.find(f.instance_id) == nullptr) {
      prepared.environment.push_back({f.instance_id, f.model_id, f.X_WO, 0.0, 1.0, false});
    }
  }
  return prepared;
}

}  // namespace apo::executor
