#pragma once

/// Temporal segmentation (§IV-A): "at the beginning of each assembly task, human intervention
/// occurs in the scene, and at end of the assembly task, the human disappears from the scene".
/// The motion measure of consecutive frames (MotionMeter) goes through a hysteresis with minimum
/// durations:
///
///   idle     -- start_frames measures >= start_threshold -->  TASK_STARTED (segment k)
///   active   -- end_frames measures <  end_threshold    -->  TASK_ENDED
///   settling -- quiet (< end_threshold) for settle_time_s -->  SCENE_STABLE + post capture of k
///   settling -- start_frames measures >= start_threshold -->  TASK_STARTED of k again (the task
///               resumed before the scene settled; its first frame is kept)
///
/// At start-up, once the scene has been quiet for initial_settle_s, one initial capture is
/// requested (the pre scene of segment 1); the pre capture of every later task is the post
/// capture of the one before. Frames are identified by their index and time stamp: a frame
/// whose index is not above the last one is ignored; a gap of more than max_frame_gap frames
/// restarts the difference from the next frame (the task state is kept). Times are the frames'
/// stamps, so the segmenter follows simulated time as well as real time.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "apo/segmenter/motion.hpp"

namespace apo::segmenter {

struct SegmenterParams {
  MotionParams motion;
  /// A task starts after start_frames consecutive measures at or above start_threshold (the
  /// fraction of changed downsampled pixels); it began with the run of measures at or above
  /// end_threshold that led up to them.
  double start_threshold = 0.002;
  int start_frames = 3;
  /// A task ends after end_frames consecutive measures below end_threshold.
  double end_threshold = 0.0005;
  int end_frames = 8;
  /// Quiet time after a task's end before the scene counts as stable and its post capture is
  /// requested [s].
  double settle_time_s = 0.5;
  /// Quiet time from the first frame before the initial capture is requested [s].
  double initial_settle_s = 0.5;
  /// Larger gaps in the frame indices restart the frame difference.
  int max_frame_gap = 5;
};

/// One camera frame: its index in the stream, its stamp [ns] and the mono8 image (not copied).
struct Frame {
  std::uint64_t index = 0;
  std::uint64_t stamp_ns = 0;
  cv::Mat image;
};

enum class EventKind { kTaskStarted, kTaskEnded, kSceneStable };

/// A verdict on the stream, as published on apo/segment/event.
struct SegmentEvent {
  EventKind kind = EventKind::kTaskStarted;
  std::uint64_t segment_id = 0;
  std::uint64_t first_frame = 0;
  /// 0 while the task runs (kTaskStarted).
  std::uint64_t last_frame = 0;
  std::uint64_t start_stamp_ns = 0;
  std::uint64_t end_stamp_ns = 0;
  /// The measure of the frame that produced the event, and the task's largest so far.
  double motion_measure = 0.0;
  double peak_motion_measure = 0.0;
  /// The stamp of the frame that produced the event.
  std::uint64_t stamp_ns = 0;
};

enum class CapturePurpose { kInitial, kPostSegment };

/// A range capture to request (apo/camera/capture_request).
struct CaptureCommand {
  CapturePurpose purpose = CapturePurpose::kInitial;
  /// The task the capture closes (0 for the initial capture).
  std::uint64_t segment_id = 0;
};

/// What one frame produced.
struct FrameResult {
  /// False if the frame was ignored (its index is not above the last one).
  bool accepted = true;
  /// The motion measure (none for the first frame and after a reset).
  std::optional<double> motion;
  std::vector<SegmentEvent> events;
  std::vector<CaptureCommand> captures;
  /// Something the operator should know (e.g. a gap reset), or empty.
  std::string warning;
};

/// What a restarted segmenter needs to go on where it was (Segmenter::snapshot / restore): its
/// numbering, whether a task runs, and that task's frames so far. The frame difference is not
/// kept: after a restore it starts again from the next frame, as after a gap.
struct SegmenterState {
  enum class Phase { kIdle, kActive, kSettling };
  std::uint64_t segments = 0;
  Phase phase = Phase::kIdle;
  bool initial_requested = false;
  bool any_task = false;
  std::uint64_t task_first_frame = 0;
  std::uint64_t task_start_stamp_ns = 0;
  std::uint64_t task_last_frame = 0;
  std::uint64_t task_end_stamp_ns = 0;
  std::uint64_t before_change_frame = 0;
  std::uint64_t before_change_stamp_ns = 0;
  double peak = 0.0;

  bool operator==(const SegmenterState&) const = default;
};

/// {"segments", "phase": "idle"|"active"|"settling", "initial_requested", "any_task",
///  "task_first_frame", "task_start_stamp_ns", "task_last_frame", "task_end_stamp_ns",
///  "before_change_frame", "before_change_stamp_ns", "peak"}
nlohmann::json state_to_json(const SegmenterState& state);
/// @throws std::invalid_argument naming the key that is missing or of the wrong type.
SegmenterState state_from_json(const nlohmann::json& j);

class Segmenter {
 public:
  /// @throws std::invalid_argument for inconsistent parameters (see validate()).
  explicit Segmenter(SegmenterParams params = {});

  /// Every problem with `params`; empty if none: thresholds in (0, 1] with end <= start,
  /// frame counts >= 1, times >= 0, max_frame_gap >= 0, motion parameters as MotionMeter.
  static std::vector<std::string> validate(const SegmenterParams& params);

  /// Processes the next frame.
  /// @throws std::invalid_argument as MotionMeter::update for an unusable image.
  FrameResult process(const Frame& frame);

  /// The state to persist after every event (see SegmenterState).
  SegmenterState snapshot() const;
  /// Goes on from `state` (a restart): the next frame is taken as the first of a stream, the
  /// quiet time for settling counts from it, and the next task gets segments + 1.
  void restore(const SegmenterState& state);

  const SegmenterParams& params() const { return params_; }
  /// Tasks started so far (the id of the latest segment).
  std::uint64_t segments() const { return segment_id_; }
  bool task_active() const { return state_ == State::kActive; }
  std::uint64_t frames_processed() const { return processed_; }
  std::uint64_t frames_ignored() const { return ignored_; }
  std::uint64_t gap_resets() const { return gap_resets_; }

 private:
  enum class State { kIdle, kActive, kSettling };

  void on_measure(const Frame& frame, double m, FrameResult& out);
  SegmentEvent event(EventKind kind, const Frame& frame, double m) const;

  SegmenterParams params_;
  MotionMeter meter_;
  State state_ = State::kIdle;
  std::uint64_t segment_id_ = 0;
  bool initial_requested_ = false;
  bool any_task_ = false;
  std::optional<std::uint64_t> last_index_;
  std::uint64_t last_stamp_ns_ = 0;
  // Consecutive measures above start_threshold and the frame the run began with.
  int high_run_ = 0;
  std::uint64_t run_first_frame_ = 0;
  std::uint64_t run_first_stamp_ns_ = 0;
  // Consecutive measures below end_threshold; the first frame of the current run of measures at
  // or above it.
  int low_run_ = 0;
  bool in_change_run_ = false;
  std::uint64_t change_run_first_frame_ = 0;
  std::uint64_t change_run_first_stamp_ns_ = 0;
  // The last frame that differed from its predecessor (measure >= end_threshold), and the
  // frame received before it: the last frame of the task if the quiet run holds.
  std::uint64_t before_change_frame_ = 0;
  std::uint64_t before_change_stamp_ns_ = 0;
  // The running task.
  std::uint64_t task_first_frame_ = 0;
  std::uint64_t task_start_stamp_ns_ = 0;
  std::uint64_t task_last_frame_ = 0;
  std::uint64_t task_end_stamp_ns_ = 0;
  double peak_ = 0.0;
  // Since when the scene has been quiet (for the initial capture and settling).
  std::uint64_t quiet_since_ns_ = 0;
  std::uint64_t processed_ = 0;
  std::uint64_t ignored_ = 0;
  std::uint64_t gap_resets_ = 0;
};

std::string_view to_string(EventKind kind);

}  // namespace apo::segmenter
