#pragma once

/// Task instantiation (Ikeuchi & Suehiro 1994, §III-D and §IV-D): from the relation transition a
/// task achieved, the chain of abstract task models that repeats it, instantiated goal first,
/// with one grasp that keeps the gripper clear of the environment.

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/planner/params.hpp"
#include "apo/planner/plan.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::planner {

/// The robot program for the task of `transition`.
///
/// The chain: if the object came from the warehouse table (!pre_in_scene), A-to-S (detach from
/// its support at the a priori start place X_WO_pre) and S-to-S (transport) come first. Then one
/// task model per consecutive pair of transition.path: the arc of the procedure graph (Fig. 10),
/// or, for a pair without an arc, the shortest chain of arcs whose intermediate relations can be
/// formed from the later relation's contacts (S to F: S-to-A, A-to-C, C-to-F). An object already
/// in the scene whose pre contacts are not kept (it was picked up) is detached (A-to-S) and
/// transported (S-to-S) first too.
///
/// The contacts of each relation on the path are the post contacts that still touch at that
/// step's configuration (face_contact_area), or, where that disagrees with the path's relation,
/// the nested subset that classifies as it.
///
/// Instantiation runs in reverse order: the last model's goal is X_WO_post, each model's demons
/// (demons.hpp) fill its approach direction, approach and entry configurations, and the previous
/// model's goal is this model's entry. The grasp demon then picks the first candidate grasp whose
/// gripper clears the environment (the post world for the assembly chain, the pre world for
/// detach and transport; workcell fixed objects missing from a world are added) along every
/// step (grasp.hpp).
///
/// The world models are the recognizer's; the planner works in them with the poses the
/// classifier's fine localization corrected (relation_classifier::corrected_world with
/// transition.world). A transition whose status is kFailed is not planned: the plan fails
/// (kTransitionFailed) with the reason "transition failed: " + transition.reason.
///
/// Never throws for bad data: an inconsistent transition or world model, a missing chain, an
/// unfillable slot or no collision-free grasp give a failed plan whose reason names the object
/// and the problem. Steps are kept in a plan that failed only for want of a grasp.
TaskPlan plan_task(const relation_classifier::Transition& transition, const WorldModel& pre_world,
                   const WorldModel& post_world, const ModelLibrary& models,
                   const Workcell& workcell, const PlannerParams& params = {});

}  // namespace apo::planner
