#pragma once

/// Task identification output (§III-C, §IV-C, §IV-D): the contacts of the manipulated object, the
/// relation before and after the task, and the chain of relations the simulated disassembly
/// passes through. Plain values; mirrors apo::msg::RelationTransition.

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

/// What a task did to the manipulated object.
struct Transition {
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
};

}  // namespace apo::relation_classifier
