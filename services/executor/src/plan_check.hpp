#pragma once

// The checks a plan passes before anything of it runs, and what its execution starts from.

#include <optional>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/executor/execution.hpp"
#include "apo/executor/params.hpp"
#include "apo/planner/plan.hpp"

namespace apo::executor {

struct PreparedPlan {
  // Non-empty: why the plan is rejected; the other fields are then unset.
  std::string rejection;
  const ObjectModel* model = nullptr;
  // The model's candidate grasp the plan names (with the plan's opening).
  Grasp grasp;
  // Where the object is before the task.
  Pose X_WO_start = Pose::Identity();
  // Every other object: the pre world's and the workcell's fixed objects it lacks.
  std::vector<ObjectInstance> environment;
};

PreparedPlan prepare_plan(const planner::TaskPlan& plan, const WorldModel& pre_world,
                          const std::optional<Observation>& observation, const ModelLibrary& models,
                          const Workcell& workcell, const ExecutorParams& params);

}  // namespace apo::executor
