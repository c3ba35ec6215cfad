#pragma once

// What `apo demo` makes of the pipeline's topics: per task (segment) the segmenter's events, the
// recognizer's post world model, the classifier's transition (with its corrected poses and
// contact repairs), the planner's plan and the executor's result, judged against the simulator's
// ground truth (read from the file it wrote, never from a topic). Gives each finished task's text
// block and JSON, and names the stage a task is stuck at.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/msg/types.hpp"

namespace apo::cli {

/// One task of the simulator's ground truth (services/sensor_sim/README.md, "Ground truth").
struct TruthTask {
  std::uint64_t segment_id = 0;
  std::string instance_id;
  std::string model_id;
  Pose X_WO_pre = Pose::Identity();
  Pose X_WO_post = Pose::Identity();
  std::uint64_t first_frame = 0;
  std::uint64_t last_frame = 0;
  std::string expected_path;  ///< e.g. "SACF"; empty if the scenario states none
};

struct Truth {
  std::string scenario;
  double frame_rate_hz = 30.0;
  double duration_s = 0.0;
  std::vector<TruthTask> tasks;
};

/// Reads the ground truth file apo-sensor-sim wrote (--ground-truth).
/// @throws ParamError naming the file and the key.
Truth load_truth(const std::filesystem::path& file);

/// When a recognized object counts as recognized: the right instance and model, within these of
/// the true pose (symmetry-aware). The defaults are issue 4's 95th-percentile accuracy.
struct RecognitionTolerance {
  double position_m = 0.003;
  double orientation_rad = 2.0 * M_PI / 180.0;
};

class DemoTracker {
 public:
  /// `models`: the scenario's model library (for symmetric pose errors); `time_scale`: the
  /// simulator's simulated seconds per wall second (to place frames in wall time).
  DemoTracker(const ModelLibrary& models, double time_scale, RecognitionTolerance tolerance);

  /// The ground truth, once the simulator has written it. Messages may come before it.
  void set_truth(Truth truth);
  bool has_truth() const { return truth_.has_value(); }
  std::size_t expected_tasks() const { return truth_ ? truth_->tasks.size() : 0; }

  void on_event(const msg::SegmentEvent& m);
  void on_world(const msg::WorldModel& m);
  void on_transition(const msg::RelationTransition& m);
  void on_plan(const msg::TaskPlan& m);
  /// `received_ns`: system clock when the demo took it.
  void on_result(const msg::ExecutionResult& m, std::uint64_t received_ns);

  /// Segments that are done (their result came, or their transition failed: such a task fails
  /// at once), whose truth is known and that were not returned before, in segment order.
  std::vector<std::uint64_t> take_finished();

  /// True once every task of the truth is done (its result came or its transition failed).
  bool all_done() const;
  /// True if every task of the truth is done, recognized (the right object near its true pose,
  /// the scenario's relation path) and verified, and no other segment appeared.
  bool all_ok() const;

  /// The task's text block (several lines, each ending in '\n').
  std::string task_text(std::uint64_t segment_id) const;
  /// The task's summary entry (services/cli/README.md, "apo demo").
  nlohmann::json task_json(std::uint64_t segment_id) const;
  /// Every task of the truth (and any extra segment), in segment order.
  nlohmann::json tasks_json() const;
  /// The distinct task models of every plan, in the order of the TaskModel enum.
  std::vector<std::string> task_models() const;
  /// One line per unfinished task: the last stage that answered and the one that did not.
  std::vector<std::string> stuck_report() const;
  /// Segments the segmenter reported beyond the truth's tasks.
  std::vector<std::uint64_t> extra_segments() const;
  std::size_t done_count() const;
  std::size_t ok_count() const;

 private:
  struct Record {
    std::optional<msg::SegmentEvent> started, ended, stable;
    std::optional<msg::WorldModel> post;
    std::optional<msg::RelationTransition> transition;
    std::optional<msg::TaskPlan> plan;
    std::optional<msg::ExecutionResult> result;
    std::uint64_t result_received_ns = 0;
    int results = 0;
    bool reported = false;
  };
  struct Judgement {
    bool done = false;
    bool recognized = false;
    bool relation_as_expected = false;
    bool verified = false;
    std::vector<std::string> problems;
    std::vector<std::string> warnings;
    bool transition_failed = false;  // the classifier could not identify the transition
    std::optional<PoseError> recognition_error;
    // The transition's corrected X_WO_post against the truth, when fine localization corrected
    // the world (the transition lists it).
    std::optional<PoseError> corrected_error;
    std::optional<PoseError> final_error_vs_truth;
    std::optional<double> latency_s;
    bool ok() const { return done && recognized && relation_as_expected && verified; }
  };

  // The result came, or the transition failed (no result needs to be waited for).
  static bool is_done(const Record& r);
  const TruthTask* truth_task(std::uint64_t segment_id) const;
  Judgement judge(std::uint64_t segment_id) const;
  double frame_s(std::uint64_t frame) const;
  // Scenario time [s] of a stamp of the camera's clock, from the task's TASK_ENDED event.
  std::optional<double> stamp_s(const Record& r, std::uint64_t stamp_ns) const;

  const ModelLibrary& models_;
  double time_scale_;
  RecognitionTolerance tolerance_;
  std::optional<Truth> truth_;
  std::map<std::uint64_t, Record> records_;
};

}  // namespace apo::cli
