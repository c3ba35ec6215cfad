#pragma once

/// A scenario played over simulated time: where every object and the arm are at time t, the
/// camera frames (frame k at t = k / frame_rate_hz), range captures, and the ground truth (object
/// poses and task boundaries in frame indices) for tests and benchmarks.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apo/common/pose.hpp"
#include "apo/common/world_model.hpp"
#include "apo/sensor_sim/brightness_renderer.hpp"
#include "apo/sensor_sim/range_renderer.hpp"
#include "apo/sensor_sim/scenario.hpp"
#include "apo/sensor_sim/scene.hpp"

namespace apo::sensor_sim {

struct SimulatorParams {
  double frame_rate_hz = 30.0;
  LightingParams lighting;
  NoiseParams range_noise;
  /// Seed of the camera noise and gain jitter; range captures take their own seed.
  std::uint64_t seed = 1;
  /// How many times the scenario's loop (its tasks from `loop_first_task` on) is played; more
  /// than 1 needs a cyclic scenario (first_not_returning).
  int repeat = 1;
};

/// When the phases of one task happen [s]: the arm leaves rest at start_s, holds the object from
/// reach_end_s, reaches the approach point at carry_end_s, sets the object into its goal at
/// place_end_s and is back at rest at end_s.
struct TaskTimes {
  double start_s = 0.0;
  double reach_end_s = 0.0;
  double carry_end_s = 0.0;
  double place_end_s = 0.0;
  double end_s = 0.0;
};

/// Where the tasks of a repeated play fall in time. Pass 1 is the whole scenario up to the end
/// of its last task; each later pass repeats the loop (the tasks from `loop_first_task` on, each
/// with its pause) `period_s` after the one before, a whole number of frames (the loop's length
/// rounded up), so that frame k of pass p shows what frame k - (p - 1) * period_frames showed in
/// pass 1; the scenario's quiet end follows the last pass. Segment ids go on across passes.
struct Playback {
  int passes = 1;
  /// The scenario's tasks (those of pass 1).
  std::size_t scenario_tasks = 0;
  std::size_t loop_first_task = 0;
  /// When the pause of the loop's first task begins in pass 1 [s].
  double loop_start_s = 0.0;
  double period_s = 0.0;
  std::uint64_t period_frames = 0;
  /// The end of the last pass's last task plus the scenario's end_s.
  double duration_s = 0.0;

  /// The tasks of each pass after the first.
  std::size_t loop_tasks() const { return scenario_tasks - loop_first_task; }
  /// Every task of every pass.
  std::size_t task_count() const {
    return scenario_tasks + static_cast<std::size_t>(passes - 1) * loop_tasks();
  }
  /// The pass time t falls in, from 0 (the first) to passes - 1.
  int pass_at(double t_s) const;
  /// The segment id of scenario task `task` (0-based) played in pass `pass` (0-based; a later
  /// pass plays only the loop's tasks): 1, 2, ... in the order they are played.
  std::uint64_t segment_id(int pass, std::size_t task) const;
};

/// The playback of `scenario` with its loop played `passes` times at `frame_rate_hz`.
/// @throws std::invalid_argument if passes < 1, the frame rate is not positive, or passes > 1
/// and the scenario is not cyclic: `scenario 'paper' cannot repeat: 'castle-1' does not return to
/// its pose before task 1 (...)`.
Playback make_playback(const Scenario& scenario, double frame_rate_hz, int passes);

/// The ground truth of one task.
struct TaskTruth {
  /// The segment id the segmenter should give it: 1, 2, 3, ... in task order, across passes.
  std::uint64_t segment_id = 0;
  /// The pass of a repeated play it belongs to (1, 2, ...).
  int pass = 1;
  std::string instance_id;
  std::string model_id;
  Pose X_WO_pre = Pose::Identity();
  Pose X_WO_post = Pose::Identity();
  TaskTimes times;
  /// False if nothing of the task is ever in the camera's view.
  bool visible = false;
  /// The first and the last frame in which the arm (or the object while it moves) is visible.
  std::uint64_t first_frame = 0;
  std::uint64_t last_frame = 0;
  std::string expected_path;
};

struct GroundTruth {
  std::string scenario;
  double frame_rate_hz = 30.0;
  /// Frames 0 .. frame_count - 1 cover the scenario; later frames show its final scene.
  std::uint64_t frame_count = 0;
  double duration_s = 0.0;
  /// How many times the loop is played, and its first task (0-based; in JSON 1-based).
  int passes = 1;
  std::size_t loop_first_task = 0;
  /// Every task of every pass, in the order they are played.
  std::vector<TaskTruth> tasks;
  WorldModel initial_world;
  WorldModel final_world;
};

/// {"scenario", "frame_rate_hz", "frame_count", "duration_s", "passes", "loop_from_task",
/// "tasks": [{"segment_id", "pass", "instance_id", "model_id", "X_WO_pre", "X_WO_post",
/// "start_s", "reach_end_s", "carry_end_s", "place_end_s", "end_s", "visible", "first_frame",
/// "last_frame", "expected_path"}], "initial_world", "final_world"} (poses and world models in
/// apo_common's JSON formats; "loop_from_task" 1-based).
nlohmann::json ground_truth_to_json(const GroundTruth& truth);

/// Writes ground_truth_to_json(truth) to `file`.
/// @throws std::runtime_error if the file cannot be written.
void write_ground_truth(const GroundTruth& truth, const std::filesystem::path& file);

class Simulator {
 public:
  /// @throws std::invalid_argument if frame_rate_hz is not positive, a sensor is unusable, or
  /// the play repeats (params.repeat > 1) a scenario that is not cyclic (make_playback).
  Simulator(Scenario scenario, SimulatorParams params);
  // Its instances point into its own model library: moving keeps them valid, copying would not.
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;
  Simulator(Simulator&&) = default;
  Simulator& operator=(Simulator&&) = default;
  ~Simulator() = default;

  const Scenario& scenario() const { return scenario_; }
  const SimulatorParams& params() const { return params_; }
  /// The phase times of the scenario's tasks in the first pass.
  const std::vector<TaskTimes>& task_times() const { return times_; }
  const Playback& playback() const { return playback_; }

  /// The end of the last task (of the last pass) plus the scenario's end_s.
  double duration_s() const { return duration_s_; }

  /// Frames covering [0, duration_s()].
  std::uint64_t frame_count() const;

  double frame_time_s(std::uint64_t frame_index) const {
    return static_cast<double>(frame_index) / params_.frame_rate_hz;
  }

  /// Every object (fixed objects, then the workcell's start objects) at time t; times after the
  /// end give the final scene. The manipulated object of the task running at t is marked; the
  /// segment id counts the tasks of every pass.
  WorldModel world_at(double t_s) const;

  /// The arm and the moving object at time t (empty between tasks).
  DynamicScene dynamic_at(double t_s) const;

  /// Renders camera frame `frame_index` into `out` (camera height rows of `step` bytes).
  /// Returns the number of pixels showing the arm or the object while it is carried.
  int render_frame(std::uint64_t frame_index, std::uint8_t* out, std::size_t step);

  /// The range image of the scene at time t (the arm is not in it), with noise from `seed`.
  RangeImageData capture_range(double t_s, std::uint64_t seed) const;

  /// The task boundaries (scanning the frames of each task for the arm) and object poses.
  GroundTruth ground_truth();

  /// The camera's renderer (its lighting and intrinsics).
  const BrightnessRenderer& camera() const { return camera_; }

 private:
  struct Instance {
    std::string instance_id;
    const ObjectModel* model = nullptr;
    Pose X_WO_start = Pose::Identity();
  };
  // The functions below take the time within the first pass (local_time_s).
  double local_time_s(double t_s) const;
  // The world at local time t, segment ids of the first pass.
  WorldModel local_world_at(double t_s) const;
  // The task running at t (between its start_s and end_s), or -1.
  int task_at(double t_s) const;
  // Pose of the task's object at t within the task.
  Pose object_pose(std::size_t task, double t_s) const;
  // True while the task's object is off its rest (between its lift and its release).
  bool object_moving(std::size_t task, double t_s) const;
  // The static layer of task `task` at t: before the task (2 i) while the object rests at its
  // place, without the object (2 i + 1) while it moves, after the task (2 i + 2) once released.
  int layer_version(std::size_t task, double t_s) const;
  const StaticLayer& static_layer(int version);
  // The arm, and the object while it moves.
  DynamicScene dynamic_scene(std::size_t task, double t_s) const;

  Scenario scenario_;
  SimulatorParams params_;
  std::vector<Instance> instances_;
  std::vector<int> task_instance_;  // instance index of each task's object
  std::vector<TaskTimes> times_;
  std::vector<std::vector<Pose>> settled_;  // poses before each task, and after the last
  Playback playback_;
  double duration_s_ = 0.0;
  BrightnessRenderer camera_;
  Scene base_scene_;  // every instance, for building static scenes
  std::map<int, StaticLayer> layers_;
};

}  // namespace apo::sensor_sim
