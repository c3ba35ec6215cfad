#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"

namespace apo {

/// One object of an instantiated world model (§IV-B, Fig. 16): which model it is and where.
struct ObjectInstance {
  /// Unique within the world model, e.g. "castle-1".
  std::string instance_id;
  /// A model of the ModelLibrary, e.g. "castle".
  std::string model_id;
  /// Pose of the object frame O in the world frame W.
  Pose X_WO = Pose::Identity();
  /// RMS point-to-surface residual of the range-data fit [m]; 0 if known a priori.
  double fit_rms_m = 0.0;
  /// Fraction in [0, 1] of the object's expected range points the fit explains; 1 if a priori.
  double fit_inlier_ratio = 1.0;
  /// True if the pose came from the range data of this capture.
  bool observed = false;
};

/// Whether a world model describes the scene before or after its segment's task.
enum class WorldPhase { kPre, kPost };

/// "pre" or "post".
std::string_view to_string(WorldPhase phase);

/// The phase named "pre" or "post", or nullopt.
std::optional<WorldPhase> parse_world_phase(std::string_view name);

/// An instantiated world model: every object known in the scene before (kPre) or after (kPost)
/// the task of `segment_id`, with the manipulated object marked (none for an initial scene).
struct WorldModel {
  std::uint64_t segment_id = 0;
  WorldPhase phase = WorldPhase::kPre;
  std::vector<ObjectInstance> objects;
  std::optional<std::string> manipulated_instance_id;

  /// The instance `instance_id`, or nullptr.
  const ObjectInstance* find(std::string_view instance_id) const;
  ObjectInstance* find(std::string_view instance_id);

  /// The manipulated instance, or nullptr if none is marked (or it is missing).
  const ObjectInstance* manipulated() const;

  /// Every problem against `models`; empty if valid: unknown model, empty or duplicate instance
  /// id, non-finite or non-rigid pose, fit_rms_m negative, fit_inlier_ratio outside [0, 1],
  /// manipulated id not among the objects.
  std::vector<std::string> validate(const ModelLibrary& models) const;
};

/// `{"segment_id": 1, "phase": "post", "manipulated": "stick-1", "objects": [{"instance_id":
/// ..., "model_id": ..., "pose": {...}, "fit_rms_m": ..., "fit_inlier_ratio": ...,
/// "observed": ...}]}`; "manipulated" is left out when none is marked.
nlohmann::json world_model_to_json(const WorldModel& world);

/// Parses the format of world_model_to_json ("manipulated" may also be null). Checks syntax
/// only; call WorldModel::validate against a library.
/// @throws ParamError naming `source` and the key, e.g. `objects[1].pose.position`.
WorldModel world_model_from_json(const nlohmann::json& j,
                                 const std::string& source = "world model");

/// The scene the paper knows a priori: the workcell's fixed objects and its movable objects at
/// their start poses, none observed or manipulated. It is the pre world of the first task, so
/// segment_id defaults to 1 and the phase is kPre.
WorldModel initial_world_model(const Workcell& workcell, std::uint64_t segment_id = 1);

}  // namespace apo
