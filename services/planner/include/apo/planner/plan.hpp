#pragma once

/// The planner's output: the instantiated task models in execution order, a plain mirror of the
/// IDL's apo::msg::PlanStep and apo::msg::TaskPlan.

#include <cstddef>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/planner/task_model.hpp"

namespace apo::planner {

/// One instantiated task model: the slots of Fig. 12 filled. Every configuration is a pose of
/// the manipulated object in the world; the gripper's pose follows as X_WO * grasp.X_OG.
///
/// How a robot runs it: with the object held, move plainly (position control) from entry_X_WO
/// through via_X_WO in order to approach_X_WO, then perform the macro from approach_X_WO to
/// goal_X_WO along approach_direction_W: a guarded translation that stops on contact and gives
/// up after max_travel_m (move-to-contact), the fitting translation between or into the contact
/// faces (insert-between, insert-into), or a plain translation (move).
struct PlanStep {
  std::size_t index = 0;  // position in execution order
  TaskModelKind task_model = TaskModelKind::kSToA;
  MotionMacro macro = MotionMacro::kMoveToContact;
  Relation from_relation = Relation::kS;
  Relation to_relation = Relation::kA;
  Pose entry_X_WO = Pose::Identity();
  Pose approach_X_WO = Pose::Identity();
  Pose goal_X_WO = Pose::Identity();
  Eigen::Vector3d approach_direction_W = Eigen::Vector3d::Zero();  // unit, or zero (no motion)
  std::vector<Pose> via_X_WO;
  double max_travel_m = 0.0;
};

enum class PlanStatus { kOk, kFailed };

/// Why a plan failed.
enum class PlanFailure {
  kNone,
  kInvalidInput,      // the transition or world models are inconsistent (names the object)
  kNothingToDo,       // the object did not move
  kNoChain,           // no task model and no chain of them in the procedure graph
  kGeometry,          // a demon cannot fill a slot (e.g. no attaching motion exists)
  kNoGrasp,           // every candidate grasp collides or does not fit the gripper
  kTransitionFailed,  // the classifier could not identify the transition (its reason follows)
};

/// A candidate grasp the planner rejected, and why.
struct GraspRejection {
  std::string grasp_id;
  std::string reason;  // e.g. "hits plate-1 (part 'slab') at the goal of step 2 (S-to-A)"
};

/// The robot program for one observed task (apo::msg::TaskPlan without the header).
struct TaskPlan {
  PlanStatus status = PlanStatus::kFailed;
  PlanFailure failure = PlanFailure::kNone;
  std::string reason;  // empty when status is kOk
  std::string manipulated_instance_id;
  std::string model_id;
  Relation goal_relation = Relation::kS;
  Grasp grasp;                  // the chosen candidate grasp; meaningful when status is kOk
  std::vector<PlanStep> steps;  // execution order: A-to-S, S-to-S, then the assembly chain
  /// The candidates tried before `grasp` (or all of them when no grasp was found), in model order.
  std::vector<GraspRejection> rejected_grasps;

  bool ok() const { return status == PlanStatus::kOk; }
};

}  // namespace apo::planner
