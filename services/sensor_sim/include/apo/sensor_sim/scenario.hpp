#pragma once

/// Demonstration scenarios (deploy/scenarios/*.json, format in services/sensor_sim/README.md): a
/// workcell and the sequence of tasks the person performs in front of the camera, each moving one
/// object to a goal pose along a carry path with given timing.

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/workcell.hpp"
#include "apo/sensor_sim/arm.hpp"

namespace apo::sensor_sim {

/// How long each phase of a task takes [s].
struct TaskTiming {
  /// The scene is quiet for this long before the arm starts (the previous task's settle time and
  /// range capture happen here).
  double pause_s = 2.5;
  /// The hand goes from rest to the object at its place.
  double reach_s = 1.0;
  /// The object is lifted and carried to its approach point.
  double carry_s = 2.0;
  /// The object moves in a straight line from the approach point into its goal pose.
  double place_s = 0.8;
  /// The hand lets go, backs off along its approach direction and returns to rest.
  double leave_s = 1.0;

  double active_s() const { return reach_s + carry_s + place_s + leave_s; }
};

/// One human assembly task (§IV-A): the person takes `instance_id` from where it is (the
/// warehouse table, or its place in the scene), carries it and sets it into X_WO_goal.
struct ScenarioTask {
  std::string instance_id;
  Pose X_WO_goal = Pose::Identity();
  /// The object's last motion is the straight line from X_WO_goal translated by approach_m to
  /// X_WO_goal (e.g. [0, 0, 0.05]: lowered 5 cm onto the goal; [0.09, 0, 0]: slid in along -x).
  Eigen::Vector3d approach_m{0.0, 0.0, 0.05};
  /// Points the object's frame passes through between the lift and the approach point, in W.
  std::vector<Eigen::Vector3d> via_m;
  /// The model grasp the hand holds the object by (always set after loading).
  std::string grasp_id;
  TaskTiming timing;
  /// The relation path the task is expected to produce, e.g. "SACF" (documentation; checked by
  /// the tests against the relation classifier). Empty if not stated.
  std::string expected_path;
};

/// A loaded and validated scenario.
struct Scenario {
  std::string name;
  std::string description;
  std::filesystem::path workcell_file;
  std::filesystem::path model_directory;
  ModelLibrary models;
  Workcell workcell;
  ArmParams arm;
  /// The scene stays quiet this long after the last task [s].
  double end_s = 3.0;
  std::vector<ScenarioTask> tasks;
  /// The first task (index into `tasks`) of the part that a repeated play repeats: tasks before
  /// it set the scene up once ("loop_from_task", 1-based, in the file; default the first task).
  std::size_t loop_first_task = 0;
};

/// How close an object must come back to its pose at the start of the loop for the scenario to
/// be played repeatedly (a jump this small between passes is invisible to the sensors).
struct LoopTolerance {
  double position_m = 1e-5;
  double orientation_rad = 1e-5;
};

/// The first movable object (in the workcell's order) that is not back, after the scenario's last
/// task, where it was before task `loop_first_task`, or nullopt if every object returns (the
/// scenario is cyclic and can be repeated). The message names the object, e.g. `'castle-1' does
/// not return to its pose before task 1 (it ends 0.68 m, 0 rad from it)`.
std::optional<std::string> first_not_returning(const Scenario& scenario,
                                               const LoopTolerance& tolerance = {});

/// Geometric tolerances of scenario validation [m].
struct PlacementTolerances {
  /// Convex pieces of two objects may overlap by at most this much.
  double penetration_m = 1e-4;
  /// An object at its goal must be within this distance of another object (supported or held).
  double contact_m = 1e-3;
};

/// Parses a scenario document. `base_directory` resolves relative paths (normally the file's
/// folder). Unknown keys, wrong types and bad values are errors; so is a "loop_from_task" whose
/// loop does not bring every object back (first_not_returning).
/// @throws ParamError naming `source` and the key, e.g.
///   `paper.json: key "tasks[2].object": unknown instance 'stik-1' (movable: block-1, ...)`,
///   `paper.json: key "workcell": ...: unknown model 'tower' (known: ...)`,
///   `paper.json: key "tasks[1].goal": 'block-1' at its goal is inside 'castle-1' (overlap 0.02
///   m)`.
Scenario scenario_from_json(const nlohmann::json& json, const std::string& source,
                            const std::filesystem::path& base_directory,
                            const PlacementTolerances& tolerances = {});

/// Loads and validates a scenario file.
/// @throws ParamError as scenario_from_json.
Scenario load_scenario(const std::filesystem::path& file,
                       const PlacementTolerances& tolerances = {});

/// Reads the arm keys (shoulder_m, rest_m, upper_arm_m, forearm_m, hand_m, *_radius_m,
/// sleeve_albedo, skin_albedo, tremor_m) of `reader` into `arm`.
/// @throws ParamError on wrong types or non-positive lengths.
void read_arm_params(ParamReader& reader, ArmParams& arm);

/// How deep the objects of `a` at X_WA and `b` at X_WB interpenetrate [m]: the deepest overlap
/// of any pair of their convex parts, a pair's overlap being the smallest overlap of their
/// projections on the separating axes (face normals and edge crosses). 0: touching; negative:
/// apart, by at least minus the value.
double overlap_depth(const ObjectModel& a, const Pose& X_WA, const ObjectModel& b,
                     const Pose& X_WB);

/// The directory of the shipped scenarios (deploy/scenarios of the source tree).
std::filesystem::path default_scenario_directory();

}  // namespace apo::sensor_sim
