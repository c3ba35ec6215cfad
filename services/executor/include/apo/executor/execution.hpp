#pragma once

/// What executing a plan gives (§IV-D, Figs. 18-20: the robot performs the recognized task and
/// the system checks it): per step a status and the contact events, overall the achieved
/// relation, the final pose and its error, and a verdict. A plain mirror of the IDL's
/// apo::msg::ExecutionResult.

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apo/common/pose.hpp"
#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/relation.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::executor {

using relation_classifier::Relation;

enum class StepStatus { kSucceeded, kFailed, kNotRun };

/// A contact of the manipulated object with an environmental object that began or ended. One
/// contact is one (object, normal direction) pair, so a block landing on two merlons of one
/// castle is one contact and a stick in a hole is four.
struct ContactEvent {
  double time_s = 0.0;  // since the start of the step (simulated)
  std::string other_instance_id;
  Eigen::Vector3d normal_W = Eigen::Vector3d::Zero();  // from the other object toward ours
  bool began = true;                                   // false: the contact ended
};

struct StepReport {
  std::size_t index = 0;
  StepStatus status = StepStatus::kNotRun;
  std::string reason;       // why it failed; empty otherwise
  double duration_s = 0.0;  // simulated; the first step includes the grasp, the last the release
  std::vector<ContactEvent> contacts;
};

enum class Verdict { kVerified, kFailed, kRejected };

/// What the observation says the task achieved, against which the execution is verified: the
/// observed post relation and pose, and where the object was before. The poses are the ones the
/// relation classifier's fine localization corrected.
struct Observation {
  std::string manipulated_instance_id;
  Relation relation = Relation::kS;
  Pose X_WO_pre = Pose::Identity();
  Pose X_WO_post = Pose::Identity();
  bool pre_in_scene = false;
  /// The transition's corrected world (Transition::world): where the environment objects are;
  /// the simulation is built at these poses (corrected_pre_world, join.hpp).
  std::vector<relation_classifier::CorrectedObject> world;
};

/// The observation a transition describes.
Observation observation_of(const relation_classifier::Transition& transition);

struct ExecutionReport {
  std::string manipulated_instance_id;
  /// One per plan step, in order (all kNotRun for a rejected plan).
  std::vector<StepReport> steps;
  /// The observed post relation (the plan's goal relation without an observation).
  Relation expected_relation = Relation::kS;
  /// The relation the classifier finds at the final pose (S if none could be found).
  relation_classifier::RelationState achieved;
  /// Where the object ended (after the settling, or where a failed step left it).
  Pose final_X_WO = Pose::Identity();
  /// final_X_WO against the observed goal pose, with the model's symmetries.
  PoseError error;
  Verdict verdict = Verdict::kRejected;
  std::string reason;  // empty only when verified
  /// The world after the execution: the pre world with the object at final_X_WO.
  WorldModel post_world;
  /// Simulated time of the whole execution [s].
  double simulated_s = 0.0;

  bool verified() const { return verdict == Verdict::kVerified; }
};

/// "succeeded", "failed", "not run".
std::string_view to_string(StepStatus status);
/// "verified", "failed", "rejected".
std::string_view to_string(Verdict verdict);

}  // namespace apo::executor
