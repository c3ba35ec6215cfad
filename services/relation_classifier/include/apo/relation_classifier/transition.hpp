#pragma once

/// Task identification output (§III-C, §IV-C, §IV-D): the contacts of the manipulated object, the
/// relation before and after the task, and the chain of relations the simulated disassembly
/// passes through. Plain values; mirrors apo::msg::RelationTransition.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/relation_classifier/relation.hpp"

namespace apo::relation_classifier {

/// A face of the manipulated object lying on a face of an environmental object: same plane,
/// opposite normals, overlap with positive area.
struct ContactPair {
  int manipulated_face = 0;  // face index in the manipulated object's model
  std::string environment_instance_id;
  int environment_face = 0;  // face index in the environment object's model
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  // environment -> manipulated object
  double overlap_area_m2 = 0.0;
};

/// One assembly relation of the manipulated object with its environment.
struct RelationState {
  Relation relation = Relation::kS;
  Dof dof = paper_dof(Relation::kS);
  std::vector<ContactPair> contacts;
  AdmissibleRegion region;
};

/// A relation on the way from pre to post and a configuration of the object in which it holds;
/// motion_W is the unit direction of the assembly motion that leaves this step toward the next
/// (zero for the last step).
struct PathStep {
  Relation relation = Relation::kS;
  Pose X_WO = Pose::Identity();
  Eigen::Vector3d motion_W = Eigen::Vector3d::Zero();
};

/// A face of an object lying on a face of another: one contact of an entry of the operation
/// dependency list.
struct FaceContact {
  int face = 0;  // face index in the object's model
  std::string other_instance_id;
  int other_face = 0;  // face index in the other object's model

  friend bool operator==(const FaceContact&, const FaceContact&) = default;
};

/// One object of the corrected world (fine localization, see fine_localization.hpp): the pose
/// the recognizer observed and the pose the face contacts correct it to, side by side, with the
/// object's entry in the operation dependency list (ODL): the objects and faces it was put
/// against, and the object its pose is kept relative to.
struct CorrectedObject {
  std::string instance_id;
  std::string model_id;
  Pose X_WO_observed = Pose::Identity();
  Pose X_WO = Pose::Identity();  // corrected; equal to X_WO_observed where nothing corrected it
  /// The ODL parent: the object this one's pose is kept relative to (moving it moves this one);
  /// empty for fixed objects, a-priori ones and objects put against fixed objects only.
  std::string depends_on;
  /// The segment whose task put it where it is; 0 for a-priori objects.
  std::uint64_t placed_in_segment = 0;
  /// The faces it was put against (its contacts when it was placed, after repair).
  std::vector<FaceContact> contacts;
};

/// A contact the wrong-relation repair dropped (noise made two faces look touching) or added
/// (a face the observation missed), and why.
struct ContactRepair {
  ContactPair contact;
  bool added = false;
  std::string reason;
};

/// Whether a transition could be identified.
enum class TransitionStatus {
  kOk,
  kFailed,  // the contacts admit no consistent configuration, or no path exists; reason says why
};

/// What a task did to the manipulated object.
struct Transition {
  TransitionStatus status = TransitionStatus::kOk;
  std::string reason;  // empty when kOk

  std::string manipulated_instance_id;
  std::string model_id;
  Pose X_WO_pre = Pose::Identity();  // before the task (its a priori start place if it came
                                     // from the warehouse table)
  Pose X_WO_post = Pose::Identity();
  bool pre_in_scene = false;  // false: the object was not in the observed scene
  RelationState pre;          // S when the object was not in the scene
  RelationState post;
  /// Assembly order, pre first and post last. E.g. S-to-E for the paper's stick: [S, E]; a block
  /// slid into a corner: [S, A, C] or [A, C]; always at least [post] (pre == post gives one step).
  std::vector<PathStep> path;
  /// Every object of the post world, observed and corrected (X_WO_post and X_WO_pre are the
  /// corrected poses of the manipulated object; the environment objects' corrected poses hold
  /// before and after the task). Empty when nothing was corrected (e.g. identify_transition on
  /// its own).
  std::vector<CorrectedObject> world;
  /// The contacts the repair changed, in the order it changed them.
  std::vector<ContactRepair> repairs;
};

}  // namespace apo::relation_classifier
