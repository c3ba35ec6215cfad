#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace apo {
class ParamReader;
}

namespace apo::planner {

/// The planner's parameters. Distances in metres, angles in radians.
struct PlannerParams {
  /// Distance from the goal back along the approach direction to the approach configuration,
  /// where plain motion ends and the macro's guarded motion begins (§IV-D: "three centimeters").
  double approach_offset_m = 0.03;
  /// Further distance back from the approach configuration to the entry (start) configuration
  /// of a model that starts in free space (§IV-D: "one centimeter").
  double start_offset_m = 0.01;
  /// A guarded motion (move-to-contact) gives up this far beyond the expected contact.
  double overtravel_m = 0.01;
  /// Height of the free space for S-to-S; unset: the workcell's transport_height_m.
  std::optional<double> transport_height_m;
  /// The gripper's boxes are grown by this much on every side for the collision checks.
  double collision_margin_m = 0.001;
  /// The open gripper comes to the grasp from this far back along its approach axis (G's z) and
  /// retreats as far after the release; both motions are checked for collisions (the executor's
  /// pregrasp_distance_m).
  double grasp_approach_m = 0.03;
  /// Straight segments of a plan are checked for gripper collisions at least this densely.
  double sample_step_m = 0.005;
  double sample_step_rad = 0.05;
  /// Face contacts at the configurations of the path (§IV-C): same plane within distance_m,
  /// opposite normals within angle_rad, overlap of at least min_area_m2.
  double contact_distance_m = 1e-3;
  double contact_angle_rad = 2.0 * 3.14159265358979323846 / 180.0;
  double contact_min_area_m2 = 1e-6;
};

/// Reads the keys of PlannerParams from `reader`'s object (missing keys keep their defaults) and
/// checks them: offsets, overtravel, margin and grasp approach >= 0, sample steps and tolerances >
/// 0, transport height finite. The caller's finish() reports unknown keys.
/// @throws ParamError naming the key.
PlannerParams read_planner_params(ParamReader& reader);

/// Parses a JSON object of PlannerParams keys; unknown keys are errors.
/// @throws ParamError naming `source` and the key.
PlannerParams planner_params_from_json(const nlohmann::json& j, const std::string& source);

/// The JSON object of `params` (transport_height_m only when set).
nlohmann::json planner_params_to_json(const PlannerParams& params);

/// The apo-planner service's configuration (config/planner.json): where the a priori data is,
/// how long to wait for a pre world model, and the planner's parameters.
struct PlannerConfig {
  /// The object model library; default: the source tree's deploy/models.
  std::filesystem::path model_directory = default_model_directory();
  /// The workcell (tables, start places, gripper, transport height); default: the source tree's
  /// deploy/workcells/paper.json.
  std::filesystem::path workcell_file = default_workcell_file();
  /// Plan with the post world as the pre world when no pre world arrived this long after the
  /// transition [s].
  double pre_world_timeout_s = 2.0;
  PlannerParams planner;

  static std::filesystem::path default_model_directory();
  static std::filesystem::path default_workcell_file();
};

/// Parses a config document: "model_directory" and "workcell" (paths; relative ones are resolved
/// against `base_directory`, normally the config file's folder), "pre_world_timeout_s" (>= 0) and
/// "planner" (an object of PlannerParams keys). Missing keys keep their defaults.
/// @throws ParamError naming `source` and the key (unknown keys included).
PlannerConfig planner_config_from_json(const nlohmann::json& j, const std::string& source,
                                       const std::filesystem::path& base_directory);

}  // namespace apo::planner
