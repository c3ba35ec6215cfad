#pragma once

/// The demons attached to the slots of the abstract task models (§III-D, Fig. 12; §IV-D). Each
/// fills slots of a PlanStep from a DemonInput and returns "" or the reason it cannot. The frames
/// in task_model.cpp name which demon fills which slot of which model.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/polyhedron.hpp"
#include "apo/common/pose.hpp"
#include "apo/planner/params.hpp"
#include "apo/planner/plan.hpp"
#include "apo/planner/task_model.hpp"
#include "apo/relation_classifier/relation.hpp"

namespace apo::planner {

/// A face contact of the manipulated object: the environment's face placed in W and the index of
/// the manipulated object's face (placed wherever the object is).
struct ContactFace {
  std::string environment_instance_id;
  int environment_face = 0;
  int manipulated_face = 0;
  FacePolygon environment_W;
};

/// What the demons of one task model see when it is instantiated.
struct DemonInput {
  const AbstractTaskModel* model = nullptr;
  const PlannerParams* params = nullptr;
  const ObjectModel* object = nullptr;  // the manipulated object's model
  /// The classified contact directions of the from and to relations.
  relation_classifier::Classification from;
  relation_classifier::Classification to;
  /// The contacts both relations share (kept during the motion).
  std::vector<ContactFace> kept_contacts;
  /// The contacts the step makes (to minus from); for A-to-S, the contacts it breaks.
  std::vector<ContactFace> changed_contacts;
  /// The direction the observed task moved the object from the from relation toward the to
  /// relation (the transition's path), zero if unknown.
  Eigen::Vector3d observed_motion_W = Eigen::Vector3d::Zero();
  /// Where the step must end: the next model's entry (already instantiated: reverse order) or
  /// the post-world configuration for the last model; unset for A-to-S (its demon computes it).
  std::optional<Pose> goal_X_WO;
  /// Where the step must start when what precedes fixes it: the pre-world configuration for the
  /// first model of an object already in the scene and for A-to-S, the departure configuration
  /// for S-to-S; unset otherwise (the entry demon computes it).
  std::optional<Pose> entry_X_WO;
  /// Free space for S-to-S: everything above this world height [m].
  double transport_height_m = 0.35;
};

// Goal-configuration demons.

/// goal = input.goal_X_WO (the post-world configuration or the next model's entry).
std::string goal_from_next(const DemonInput& input, PlanStep& step);
/// A-to-S: goal = the departure configuration, departure_configuration(entry, direction).
std::string goal_departure(const DemonInput& input, PlanStep& step);

// Approach-direction demons.

/// Move-to-contact (S-to-A, A-to-C, B-to-D, C-to-F, D-to-G, E-to-H; Table II): the pure
/// attaching motion toward the new contact face(s) among the maintaining motions of the from
/// relation: d = -P(N) / |P(N)|, N the sum of the new contact directions, P the projection onto
/// the from relation's maintaining set (all of R^3 for S: d = -N, the inverse contact normal; the
/// constraint plane of A or B: perpendicular to the intersection line for A-to-C; the line of
/// C, D or E: along it, toward the new face).
std::string direction_attach_toward_new_contact(const DemonInput& input, PlanStep& step);
/// S-to-B, A-to-B (insert-between, move; Table II: translate along the contact faces): the
/// observed motion projected onto the plane of the B faces; without an observation, away from the
/// side where the new contact faces stick out, else any direction in the plane.
std::string direction_along_contact_plane(const DemonInput& input, PlanStep& step);
/// S-, A-, B-, C-, D-to-E (insert-into, insert-between, move): along E's insertion axis, the way
/// the observed motion goes; without an observation, into the faces (away from the side where the
/// manipulated faces stick out), else downward.
std::string direction_along_insert_axis(const DemonInput& input, PlanStep& step);
/// A-to-S: the pure detaching motion of A, along its contact normal.
std::string direction_detach(const DemonInput& input, PlanStep& step);
/// S-to-S: the direction of the last leg (down from the transport height onto the goal).
std::string direction_transport(const DemonInput& input, PlanStep& step);

// Approach-configuration demons (also set max_travel_m).

/// Move-to-contact: approach = goal - d * approach_offset (§IV-D); max travel = approach offset +
/// overtravel. The offset shrinks when the from relation's contacts would not survive it (below).
std::string approach_guarded(const DemonInput& input, PlanStep& step);
/// Insert-between, insert-into and move into a relation (lateral macros): approach = goal - d *
/// (fit + approach_offset), where fit is how far the object must back out along -d before the
/// faces of the new contacts no longer overlap (the insertion depth); max travel = fit + offset.
std::string approach_fitting(const DemonInput& input, PlanStep& step);
/// A-to-S: the detach starts at once: approach = entry; max travel = |goal - entry|.
std::string approach_detach(const DemonInput& input, PlanStep& step);
/// S-to-S: no macro motion: approach = goal, max travel 0.
std::string approach_transport(const DemonInput& input, PlanStep& step);

// Entry-configuration demons.

/// entry = input.entry_X_WO if given (the object is already there), else approach - d *
/// start_offset (§IV-D: the start configuration, 1 cm before the approach configuration).
std::string entry_before_approach(const DemonInput& input, PlanStep& step);
/// A-to-S: entry = input.entry_X_WO (the object's a priori start place).
std::string entry_given(const DemonInput& input, PlanStep& step);
/// S-to-S: entry = input.entry_X_WO (the departure); via points: straight up to the transport
/// level (the object's lowest point at transport_height_m, departure orientation), then across
/// to above the goal (goal orientation, same level); the last leg goes down onto the goal.
std::string entry_transport(const DemonInput& input, PlanStep& step);

/// The departure configuration of a detach from `X_WO`: translated along the unit `direction` by
/// approach_offset_m + start_offset_m (the mirror of S-to-A's start configuration).
Pose departure_configuration(const Pose& X_WO, const Eigen::Vector3d& direction,
                             const PlannerParams& params);

/// X translated by t (rotation kept).
Pose translated(const Pose& X, const Eigen::Vector3d& t);

/// How far the object must back out along -d from `goal_X_WO` before the faces of the changed
/// (new) contacts no longer overlap: max over them of slide_distance(manipulated face at the goal,
/// environment face, -d), at least 0. The fit of the lateral macros (the insertion depth).
double fit_distance(const DemonInput& input, const Pose& goal_X_WO, const Eigen::Vector3d& d);

/// The factor in [0, 1] applied to the approach and start offsets of a model. 1 unless the from
/// relation's kept contacts would slide off: the whole back-off (fit + offsets) is kept within
/// half of the shortest slide distance of a kept contact along -d, so the entry configuration
/// still holds the from relation (e.g. E-to-H in a 4 cm hole backs off 2 cm, not 4 cm). With a
/// given entry (the object is already in the scene) the approach also stays between entry and
/// goal.
double offset_scale(const DemonInput& input, const Pose& goal_X_WO, const Eigen::Vector3d& d,
                    double fit_m);

}  // namespace apo::planner
