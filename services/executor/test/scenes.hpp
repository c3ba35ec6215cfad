#pragma once

// Test scenes for the executor: the paper's workcell and objects, observed tasks (pre and post
// world models) with the transition the relation classifier identifies and the plan the planner
// makes for it.

#include <cstdint>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/executor/execution.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::executor::testing {

// The source tree (for deploy/).
std::string source_dir();

// The shipped models and the paper's workcell.
const ModelLibrary& deploy_models();
const Workcell& paper_workcell();

// A pose with translation (x, y, z) and rotation rotation_from_rpy(roll, pitch, yaw).
Pose at(double x, double y, double z, double roll = 0.0, double pitch = 0.0, double yaw = 0.0);

// One observed task.
struct Task {
  WorldModel pre;
  WorldModel post;
  relation_classifier::Transition transition;
  planner::TaskPlan plan;

  Observation observation() const { return observation_of(transition); }
  // The relations of the transition's path as letters, e.g. "SEH".
  std::string path_letters() const;
};

// The task of segment `segment` that moves `instance_id` from where it is in `pre` to X_WO_post
// in `workcell`. Throws if the classifier cannot identify it.
Task make_task(const WorldModel& pre, const std::string& instance_id, const Pose& X_WO_post,
               std::uint64_t segment, const Workcell& workcell = paper_workcell(),
               const ModelLibrary& models = deploy_models());

// The paper's three tasks (deploy/scenarios/paper.json): the castle onto the work table, the
// block onto the castle over its centre and right merlons, the stick through the block's hole
// onto the castle's right crenel floor. Each pre world is the previous post world.
const std::vector<Task>& paper_tasks();

// A fixed axis-aligned box [min_W, max_W] named `id`: adds the model "fixture_<id>" to `models`
// and returns the instance to put into a world.
ObjectInstance add_box(ModelLibrary& models, const std::string& id, const Eigen::Vector3d& min_W,
                       const Eigen::Vector3d& max_W);

// The verdict, reason, and per step the status, duration, reason and contact events, for test
// failure messages.
std::string describe(const ExecutionReport& report);

}  // namespace apo::executor::testing
