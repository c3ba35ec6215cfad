#pragma once

/// The grasp slot (§III-D item 5, §IV-D): "several candidate grasp points are registered to each
/// abstract object model. One is chosen by considering the collision among the environmental
/// objects in the instantiated post-world model."

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/planner/geometry.hpp"
#include "apo/planner/params.hpp"
#include "apo/planner/plan.hpp"

namespace apo::planner {

/// The object configurations at which a step is checked, in order: entry, via points, approach,
/// goal; each consecutive pair is a straight segment (translation interpolated linearly, rotation
/// by slerp).
std::vector<Pose> step_waypoints(const PlanStep& step);

/// The first place where the gripper holding the object with `grasp` hits an environmental body
/// along `steps` (every segment sampled at least every sample_step_m and sample_step_rad, both
/// ends included; boxes grown by collision_margin_m), described as "hits block-1 (part 'wall_-x')
/// at the goal of step 2 (S-to-A)"; nullopt if it hits nothing. `environments[i]` is the
/// environment of `steps[i]`. The open gripper's approach to the grasp (from grasp_approach_m
/// back along G's z to the grasp at the first entry, in the first step's environment) and its
/// retreat after the release (as far back from the grasp at the last goal, in the last step's)
/// are checked too: "hits block-4 (part 'wall_+x') while reaching for the grasp at the entry of
/// step 0 (A-to-S)".
std::optional<std::string> find_gripper_collision(
    const Grasp& grasp, const Gripper& gripper, std::span<const PlanStep> steps,
    std::span<const std::vector<ConvexBody>* const> environments, const PlannerParams& params);

/// The outcome of the grasp demon.
struct GraspChoice {
  std::optional<Grasp> grasp;
  /// The candidates rejected before the chosen one (all of them if none was chosen).
  std::vector<GraspRejection> rejected;
};

/// The first candidate grasp of `model`, in model order, that the gripper can open for and
/// whose gripper hits nothing along `steps` (find_gripper_collision).
GraspChoice choose_grasp(const ObjectModel& model, const Gripper& gripper,
                         std::span<const PlanStep> steps,
                         std::span<const std::vector<ConvexBody>* const> environments,
                         const PlannerParams& params);

}  // namespace apo::planner
