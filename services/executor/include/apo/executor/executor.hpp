#pragma once

/// The robot side of §IV-D (Figs. 18-20): a task plan executed in a Bullet physics world with a
/// simulated parallel-jaw gripper, and the result verified against the observation.
///
/// The world: the pre world's objects and the workcell's fixed objects as fixed bodies (convex
/// parts as hulls shrunk by a 0.1 mm margin, non-convex objects as compounds of their parts),
/// the manipulated object as a dynamic body where it is (in the pre world, else where the
/// observation or the workcell puts it), the gripper (palm and two fingers) as a kinematic body.
///
/// The robot holds the object rigidly in the planned grasp and drives it along the plan: the
/// gripper comes down to the grasp open, closes, and then, per step, moves plainly (position
/// control) through the via points to the approach configuration and runs the step's macro from
/// there (Table II):
///   move             plain translation to the goal;
///   move-to-contact  a guarded translation along the approach direction that stops when a face
///                    the goal touches is reached, then turns the object about the touched
///                    points until its faces lie flat on the environment's, pressing on lightly;
///   insert-between   fits the object between the pair of faces (goal orientation, position
///                    corrected along the faces' normals), then translates along them;
///   insert-into      aligns the object with the insertion axis (goal orientation, position on
///                    the axis through the goal), then translates along it.
/// After the last step it opens the jaws, retracts, and lets the object settle under gravity.
///
/// Failures (the step fails with a reason, later steps are not run): the gripper touching the
/// environment; an unexpected contact of the object (during plain motion any contact it did not
/// already have; during a macro also one the goal configuration does not have); no contact
/// within the step's max travel, or contact farther than the position tolerance from the goal;
/// a jam (the object lags its commanded pose while contacts hold it); a step ending in another
/// relation than planned; the object moving after the release.
///
/// Verification: the relation classifier's core classifies the final configuration; VERIFIED
/// only if every step succeeded, the relation is the observed post relation, and the final pose
/// is within the tolerances of the observed goal (symmetry-aware).

#include <optional>
#include <string>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/executor/execution.hpp"
#include "apo/executor/params.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/contacts.hpp"

namespace apo::executor {

class Executor {
 public:
  Executor(ModelLibrary models, Workcell workcell, ExecutorParams params = {});

  /// Why `plan` cannot be executed in `pre_world`, or nullopt: a failed plan (its reason), no
  /// steps, an unknown model or grasp, a grasp the gripper cannot open for or whose opening is
  /// narrower than the object, a non-finite or non-rigid configuration, a bad approach direction
  /// or max travel, a step whose macro or relations are not its task model's, steps that do not
  /// chain (an entry not at the previous goal, a from relation not the previous to relation), a
  /// first entry away from where the object is, an object whose place is unknown, or an
  /// observation about another object.
  std::optional<std::string> check_plan(
      const planner::TaskPlan& plan, const WorldModel& pre_world,
      const std::optional<Observation>& observation = std::nullopt) const;

  /// Executes `plan` from `pre_world` and verifies the result against `observation` (without
  /// one, against the plan's goal relation and last goal configuration). A plan check_plan
  /// refuses is REJECTED and nothing of it runs. Never throws for bad data.
  ExecutionReport execute(const planner::TaskPlan& plan, const WorldModel& pre_world,
                          const std::optional<Observation>& observation = std::nullopt) const;

  const ModelLibrary& models() const { return shapes_.models(); }
  const Workcell& workcell() const { return workcell_; }
  const ExecutorParams& params() const { return params_; }

 private:
  relation_classifier::ShapeLibrary shapes_;
  Workcell workcell_;
  ExecutorParams params_;
};

}  // namespace apo::executor
