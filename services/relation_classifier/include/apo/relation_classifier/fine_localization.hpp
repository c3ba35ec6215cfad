#pragma once

/// Fine localization from face contacts (the APO sequel by Suehiro & Ikeuchi): once the face
/// contacts of a task are identified, the observed poses are corrected so that every vertex of a
/// contact face's overlap polygon lies on the plane of its partner face and the two normals are
/// opposite. The correction is a weighted least-squares problem on SE(3) solved by
/// Levenberg-Marquardt: the contact residuals are stiff, each object's deviation from its
/// observation is soft (weighted by the recognizer's accuracy), so the constrained directions
/// move onto the constraints and the directions the contacts leave free (the lineality space of
/// the admissible region) keep their observed values.
///
/// Several objects can be solved together: with the operation dependency list
/// (observation_correction.hpp) an earlier object's pose is kept relative to the object it was
/// put against (its ODL parent), so its deviation is measured against the parent's correction,
/// and a later, tighter observation moves it along the directions its own contacts leave free.
///
/// Clearance fits are centred: two contacts of one object whose environment faces face each
/// other (the stick between the walls of the block's hole) are not each pulled to zero distance
/// but to equal distances, so the object sits in the middle of the clearance.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/relation_classifier/contacts.hpp"

namespace apo::relation_classifier {

/// Weights, bounds and tolerances of fine localization and of the wrong-relation repair.
struct FineLocalizationParams {
  /// False: poses are used as observed (no correction, no repair), the system of Part I.
  bool enabled = true;
  /// How far the recognizer's poses are trusted (1 sigma) [m], [rad].
  double observation_sigma_m = 3e-4;
  double observation_sigma_rad = 0.3 * 3.14159265358979323846 / 180.0;
  /// How exactly the contact equations are enforced (1 sigma) [m], [rad].
  double constraint_sigma_m = 1e-6;
  double constraint_sigma_rad = 1e-5;
  /// Levenberg-Marquardt iterations at most.
  int max_iterations = 20;
  /// Contacts of one object whose environment normals are opposite within this angle are a
  /// clearance pair and are centred [rad].
  double pair_angle_rad = 3.0 * 3.14159265358979323846 / 180.0;
  /// After correction every contact equation must hold within these [m], [rad]; otherwise the
  /// contact set is inconsistent.
  double residual_tolerance_m = 1e-4;
  double residual_tolerance_rad = 2e-3;
  /// A corrected object may lie inside another by at most this much [m].
  double penetration_tolerance_m = 2e-4;
  /// A correction that moves an object farther than this from its observation is refused as a
  /// wrong observation [m], [rad].
  double max_correction_m = 5e-3;
  double max_correction_rad = 5.0 * 3.14159265358979323846 / 180.0;
  /// Faces this near to parallel and this near to each other are candidate missed contacts of the
  /// repair [m], [rad].
  double repair_distance_m = 5e-3;
  double repair_angle_rad = 6.0 * 3.14159265358979323846 / 180.0;
  /// The repair changes at most this many contacts (drops and additions together; coplanar face
  /// pairs of one contact count once).
  int max_repair_changes = 2;
  /// A candidate contact within the observation error is added when the set stays consistent
  /// and the weighted deviation from the observations grows by at most this (chi-square; 16.3 is
  /// the 99.9 % quantile with 3 degrees of freedom).
  double snap_chi2 = 16.3;
};

/// One object of a localization problem.
struct LocalizedObject {
  std::string instance_id;
  std::shared_ptr<const ContactShape> shape;
  /// Where it is before the correction: its observation (or its earlier corrected pose).
  Pose X_WO = Pose::Identity();
  /// True if the solver may move it.
  bool variable = false;
  /// Index of the object its deviation is measured against (its ODL parent, which must be a
  /// variable too), or -1: the deviation is measured against the world.
  int parent = -1;
};

/// What a contact constraint asks for.
enum class ContactKind {
  /// The face lies on the partner's plane with opposite normals (centred in a clearance pair).
  kContact,
  /// The face only keeps out of the partner: no point of its overlap lies inside the partner's
  /// plane; nothing pulls it onto the plane or turns it (an observation pushed out of the
  /// objects it was seen inside).
  kKeepOut,
};

/// A face `face` of object `object` lying on face `other_face` of object `other` (indices into
/// LocalizationProblem::objects).
struct ContactConstraint {
  int object = 0;
  int face = 0;
  int other = 0;
  int other_face = 0;
  ContactKind kind = ContactKind::kContact;
};

struct LocalizationProblem {
  std::vector<LocalizedObject> objects;
  std::vector<ContactConstraint> contacts;
  /// Where the solve starts, one pose per object, e.g. the solution of a problem with one
  /// contact less; the overlaps are taken there. Empty: at the objects' X_WO. The deviations
  /// are measured from X_WO either way, and objects that are no variables stay at X_WO.
  std::vector<Pose> start;
};

/// How well one contact equation holds.
struct ContactResidual {
  ContactConstraint contact;
  /// Largest distance of an overlap vertex from the partner plane, or for a clearance pair the
  /// distance from the middle of the clearance and the flatness; for a keep-out constraint the
  /// depth of the deepest vertex inside the partner's plane [m].
  double distance_m = 0.0;
  /// Angle between the face normal and the reversed partner normal (0 for keep-out) [rad].
  double angle_rad = 0.0;
  /// Mean gap to the partner plane (negative: inside it); for keep-out the smallest gap [m].
  double gap_m = 0.0;
  /// True if centred against an opposite contact.
  bool paired = false;
};

struct LocalizationResult {
  /// Corrected poses, one per object of the problem (objects that are not variables keep theirs).
  std::vector<Pose> X_WO;
  std::vector<ContactResidual> residuals;
  /// Largest residual over all contacts [m], [rad].
  double max_distance_m = 0.0;
  double max_angle_rad = 0.0;
  /// The weighted deviation from the observations (chi-square of the soft terms).
  double deviation_cost = 0.0;
  int iterations = 0;
  bool converged = false;
};

/// Solves `problem`. A contact with no overlap at the starting poses contributes only its normal
/// equation. Throws std::invalid_argument for a contact naming an object or face out of range,
/// an object without shape, a non-finite pose, a parent that is no variable, or a dependency
/// cycle through the parents (the message names the objects).
LocalizationResult localize(const LocalizationProblem& problem,
                            const FineLocalizationParams& params = {});

/// The vertices of the overlap polygon of face `face` of `shape` at X_WO with face `other_face`
/// of `other` at X_WP (the face projected along the partner's normal onto the partner's plane and
/// clipped with it), on the face itself, in the object frame O. Empty when they do not overlap.
std::vector<Eigen::Vector3d> overlap_vertices_O(const ContactShape& shape, const Pose& X_WO,
                                                int face, const ContactShape& other,
                                                const Pose& X_WP, int other_face);

}  // namespace apo::relation_classifier
