#pragma once

/// The executor's parameters (config/executor.json), parsed in one place. Lengths in metres,
/// angles in radians, times in (simulated) seconds.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apo/relation_classifier/identification.hpp"

namespace apo {
class ParamReader;
}

namespace apo::executor {

/// How plans are simulated, monitored and verified.
struct ExecutorParams {
  // Simulation (Bullet, fixed step).
  /// Fixed simulation step.
  double time_step_s = 1.0 / 240.0;
  /// Iterations of Bullet's sequential impulse solver per step.
  int solver_iterations = 50;
  /// Collision margin of every convex part. Parts are shrunk by it, so the margin-rounded shape
  /// matches the model and face contacts are real (Bullet's 4 cm default would float the parts).
  double collision_margin_m = 1e-4;
  /// Coulomb friction coefficient of every body (Bullet multiplies the two of a pair).
  double friction = 0.5;
  double gravity_m_s2 = 9.81;

  // Motion.
  /// Speed of plain (position-controlled) motion between waypoints.
  double move_speed_m_s = 0.1;
  /// Speed of a macro's motion from the approach configuration on (guarded, fitting).
  double guarded_speed_m_s = 0.02;
  /// Rotation speed of plain motion.
  double rotation_speed_rad_s = 0.5;
  /// The gripper comes to the grasp from this far back along its approach axis (open), and
  /// retracts as far after the release.
  double pregrasp_distance_m = 0.03;
  /// Move-to-contact: after the contact, the object is turned so its faces lie flat on the
  /// environment's, pressed on by this much and held for align_time_s.
  double contact_preload_m = 1e-4;
  double align_time_s = 0.1;
  /// The object settles under gravity this long after the release (the gripper's retreat
  /// included) before its motion is measured.
  double settle_time_s = 0.5;

  // Monitoring.
  /// Two bodies closer than this are in contact (contact events, guarded stops).
  double contact_distance_m = 1e-4;
  /// Contact normals within this angle of an expected contact's normal are that contact.
  double contact_match_angle_rad = 0.2;
  /// A contact the plan does not expect is a collision once it pushes with more than this force
  /// or the bodies overlap by more than this depth (the gripper, moved kinematically, by depth
  /// only); one that only grazes, such as an edge sliding along a coplanar face, is not.
  double collision_force_n = 0.02;
  double collision_depth_m = 5e-5;
  /// The held object lagging its commanded pose by more than this (a stalled insertion, a
  /// blocked motion) is a jam.
  double jam_lag_m = 5e-4;
  double jam_angle_rad = 0.035;
  /// The object moving more than this between the release and the end of the settling is a
  /// failure.
  double release_tolerance_m = 1e-3;
  double release_tolerance_rad = 0.0175;

  // Plan checks.
  /// A step's entry must equal the previous step's goal within these.
  double chain_tolerance_m = 1e-4;
  double chain_tolerance_rad = 1e-3;
  /// The first step's entry must be within these of where the object is; it is grasped where it
  /// is, so an offset within them shows in the final pose.
  double start_tolerance_m = 5e-3;
  double start_tolerance_rad = 0.05;

  // Verification.
  /// The final pose must be within these of the observed goal (symmetry-aware).
  double position_tolerance_m = 2e-3;
  double orientation_tolerance_rad = 0.035;
  /// Contacts and relations of the achieved configuration (as the relation classifier's).
  relation_classifier::IdentificationParams identification;
};

/// Reads the keys of ExecutorParams (flat, as named above) from `reader`'s object, except
/// `identification`; missing keys keep their values. Checks: time step in (0, 0.02], solver
/// iterations >= 1, speeds, margin and tolerances > 0, friction, gravity, preload and times >= 0.
/// The caller's finish() reports unknown keys.
/// @throws ParamError naming the key.
void read_executor_params(ParamReader& reader, ExecutorParams& params);

/// The apo-executor service's configuration (config/executor.json).
struct ExecutorConfig {
  /// The object model library; default: the source tree's deploy/models.
  std::filesystem::path model_directory = default_model_directory();
  /// The workcell (tables, start places, gripper); default: the source tree's
  /// deploy/workcells/paper.json.
  std::filesystem::path workcell_file = default_workcell_file();
  /// Execute with a pre world rebuilt from the post world (the manipulated object put back where
  /// the transition says it was) when no pre world arrived this long after the plan [s].
  double pre_world_timeout_s = 2.0;
  ExecutorParams executor;

  static std::filesystem::path default_model_directory();
  static std::filesystem::path default_workcell_file();
};

/// Parses a config document: "model_directory" and "workcell" (relative paths are resolved
/// against `base_directory`), "pre_world_timeout_s" (>= 0), "executor" (an object of
/// ExecutorParams keys) and "identification" ({"contacts": {...}, "classifier": {...},
/// "path": {...}} as in the relation classifier's config). Missing keys keep their defaults.
/// @throws ParamError naming `source` and the key (unknown keys included).
ExecutorConfig executor_config_from_json(const nlohmann::json& j, const std::string& source,
                                         const std::filesystem::path& base_directory);

}  // namespace apo::executor
