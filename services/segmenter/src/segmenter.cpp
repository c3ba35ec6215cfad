#include "apo/segmenter/segmenter.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <type_traits>

namespace apo::segmenter {
namespace {

std::string join(const std::vector<std::string>& problems) {
  std::string s;
  for (const std::string& p : problems) {
    s += (s.empty() ? "" : "; ") + p;
  }
  return s;
}

std::uint64_t elapsed_ns(std::uint64_t from, std::uint64_t to) { return to > from ? to - from : 0; }

std::uint64_t seconds_to_ns(double s) { return static_cast<std::uint64_t>(std::llround(s * 1e9)); }

}  // namespace

std::string_view to_string(EventKind kind) {
  switch (kind) {
    case EventKind::kTaskStarted:
      return "task_started";
    case EventKind::kTaskEnded:
      return "task_ended";
    case EventKind::kSceneStable:
      return "scene_stable";
  }
  return "?";
}

std::vector<std::string> Segmenter::validate(const SegmenterParams& p) {
  std::vector<std::string> problems;
  if (p.motion.downsample < 1) {
    problems.emplace_back("motion.downsample must be at least 1");
  }
  if (!(p.motion.pixel_threshold > 0.0)) {
    problems.emplace_back("motion.pixel_threshold must be positive");
  }
  if (!(p.start_threshold > 0.0 && p.start_threshold <= 1.0)) {
    problems.emplace_back("start_threshold must be in (0, 1]");
  }
  if (!(p.end_threshold > 0.0 && p.end_threshold <= p.start_threshold)) {
    problems.emplace_back("end_threshold must be in (0, start_threshold]");
  }
  if (p.start_frames < 1) {
    problems.emplace_back("start_frames must be at least 1");
  }
  if (p.end_frames < 1) {
    problems.emplace_back("end_frames must be at least 1");
  }
  if (!(p.settle_time_s >= 0.0)) {
    problems.emplace_back("settle_time_s must not be negative");
  }
  if (!(p.initial_settle_s >= 0.0)) {
    problems.emplace_back("initial_settle_s must not be negative");
  }
  if (p.max_frame_gap < 0) {
    problems.emplace_back("max_frame_gap must not be negative");
  }
  return problems;
}

namespace {

const SegmenterParams& checked(const SegmenterParams& params) {
  if (const std::vector<std::string> problems = Segmenter::validate(params); !problems.empty()) {
    throw std::invalid_argument("segmenter: " + join(problems));
  }
  return params;
}

}  // namespace

Segmenter::Segmenter(SegmenterParams params) : params_(checked(params)), meter_(params_.motion) {}

SegmenterState Segmenter::snapshot() const {
  SegmenterState s;
  s.segments = segment_id_;
  s.phase = state_ == State::kActive     ? SegmenterState::Phase::kActive
            : state_ == State::kSettling ? SegmenterState::Phase::kSettling
                                         : SegmenterState::Phase::kIdle;
  s.initial_requested = initial_requested_;
  s.any_task = any_task_;
  s.task_first_frame = task_first_frame_;
  s.task_start_stamp_ns = task_start_stamp_ns_;
  s.task_last_frame = task_last_frame_;
  s.task_end_stamp_ns = task_end_stamp_ns_;
  s.before_change_frame = before_change_frame_;
  s.before_change_stamp_ns = before_change_stamp_ns_;
  s.peak = peak_;
  return s;
}

void Segmenter::restore(const SegmenterState& s) {
  meter_.reset();
  last_index_.reset();
  last_stamp_ns_ = 0;
  high_run_ = 0;
  low_run_ = 0;
  in_change_run_ = false;
  segment_id_ = s.segments;
  state_ = s.phase == SegmenterState::Phase::kActive     ? State::kActive
           : s.phase == SegmenterState::Phase::kSettling ? State::kSettling
                                                         : State::kIdle;
  initial_requested_ = s.initial_requested;
  any_task_ = s.any_task;
  task_first_frame_ = s.task_first_frame;
  task_start_stamp_ns_ = s.task_start_stamp_ns;
  task_last_frame_ = s.task_last_frame;
  task_end_stamp_ns_ = s.task_end_stamp_ns;
  before_change_frame_ = s.before_change_frame;
  before_change_stamp_ns_ = s.before_change_stamp_ns;
  peak_ = s.peak;
}

namespace {

std::string_view phase_name(SegmenterState::Phase p) {
  switch (p) {
    case SegmenterState::Phase::kIdle:
      return "idle";
    case SegmenterState::Phase::kActive:
      return "active";
    case SegmenterState::Phase::kSettling:
      return "settling";
  }
  return "?";
}

template <class T>
T field(const nlohmann::json& j, const char* key) {
  if (!j.contains(key)) {
    throw std::invalid_argument(std::string("segmenter state: '") + key + "' is missing");
  }
  const nlohmann::json& v = j[key];
  if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) {
      throw std::invalid_argument(std::string("segmenter state: '") + key + "' must be a boolean");
    }
  } else if constexpr (std::is_same_v<T, double>) {
    if (!v.is_number()) {
      throw std::invalid_argument(std::string("segmenter state: '") + key + "' must be a number");
    }
  } else {
    if (!v.is_number_unsigned()) {
      throw std::invalid_argument(std::string("segmenter state: '") + key +
                                  "' must be an unsigned integer");
    }
  }
  return v.get<T>();
}

}  // namespace

nlohmann::json state_to_json(const SegmenterState& s) {
  return {{"segments", s.segments},
          {"phase", phase_name(s.phase)},
          {"initial_requested", s.initial_requested},
          {"any_task", s.any_task},
          {"task_first_frame", s.task_first_frame},
          {"task_start_stamp_ns", s.task_start_stamp_ns},
          {"task_last_frame", s.task_last_frame},
          {"task_end_stamp_ns", s.task_end_stamp_ns},
          {"before_change_frame", s.before_change_frame},
          {"before_change_stamp_ns", s.before_change_stamp_ns},
          {"peak", s.peak}};
}

SegmenterState state_from_json(const nlohmann::json& j) {
  if (!j.is_object()) {
    throw std::invalid_argument("segmenter state: not a JSON object");
  }
  SegmenterState s;
  s.segments = field<std::uint64_t>(j, "segments");
  if (!j.contains("phase") || !j["phase"].is_string()) {
    throw std::invalid_argument("segmenter state: 'phase' must be a string");
  }
  const std::string phase = j["phase"];
  if (phase == "idle") {
    s.phase = SegmenterState::Phase::kIdle;
  } else if (phase == "active") {
    s.phase = SegmenterState::Phase::kActive;
  } else if (phase == "settling") {
    s.phase = SegmenterState::Phase::kSettling;
  } else {
    throw std::invalid_argument("segmenter state: 'phase' must be idle, active or settling, not '" +
                                phase + "'");
  }
  s.initial_requested = field<bool>(j, "initial_requested");
  s.any_task = field<bool>(j, "any_task");
  s.task_first_frame = field<std::uint64_t>(j, "task_first_frame");
  s.task_start_stamp_ns = field<std::uint64_t>(j, "task_start_stamp_ns");
  s.task_last_frame = field<std::uint64_t>(j, "task_last_frame");
  s.task_end_stamp_ns = field<std::uint64_t>(j, "task_end_stamp_ns");
  s.before_change_frame = field<std::uint64_t>(j, "before_change_frame");
  s.before_change_stamp_ns = field<std::uint64_t>(j, "before_change_stamp_ns");
  s.peak = field<double>(j, "peak");
  if (s.phase != SegmenterState::Phase::kIdle && s.segments == 0) {
    throw std::invalid_argument("segmenter state: a task runs but no segment was started");
  }
  return s;
}

FrameResult Segmenter::process(const Frame& frame) {
  FrameResult out;
  if (last_index_ && frame.index <= *last_index_) {
    ++ignored_;
    out.accepted = false;
    return out;
  }
  if (last_index_) {
    const std::uint64_t gap = frame.index - *last_index_ - 1;
    if (gap > static_cast<std::uint64_t>(params_.max_frame_gap)) {
      meter_.reset();
      ++gap_resets_;
      std::ostringstream s;
      s << gap << " frames missing before frame " << frame.index
        << ": the frame difference restarts";
      out.warning = s.str();
    }
  } else {
    quiet_since_ns_ = frame.stamp_ns;
  }
  out.motion = meter_.update(frame.image);  // throws for an unusable image: nothing changed
  ++processed_;
  if (out.motion) {
    on_measure(frame, *out.motion, out);
  }
  last_index_ = frame.index;
  last_stamp_ns_ = frame.stamp_ns;
  return out;
}

SegmentEvent Segmenter::event(EventKind kind, const Frame& frame, double m) const {
  SegmentEvent e;
  e.kind = kind;
  e.segment_id = segment_id_;
  e.first_frame = task_first_frame_;
  e.start_stamp_ns = task_start_stamp_ns_;
  if (kind != EventKind::kTaskStarted) {
    e.last_frame = task_last_frame_;
    e.end_stamp_ns = task_end_stamp_ns_;
  }
  e.motion_measure = m;
  e.peak_motion_measure = peak_;
  e.stamp_ns = frame.stamp_ns;
  return e;
}

void Segmenter::on_measure(const Frame& frame, double m, FrameResult& out) {
  const bool high = m >= params_.start_threshold;
  const bool changed = m >= params_.end_threshold;
  if (changed) {
    if (!in_change_run_) {
      change_run_first_frame_ = frame.index;
      change_run_first_stamp_ns_ = frame.stamp_ns;
      in_change_run_ = true;
    }
    // This frame differs from the one before: the scene is static at the earliest from here.
    before_change_frame_ = *last_index_;
    before_change_stamp_ns_ = last_stamp_ns_;
    quiet_since_ns_ = frame.stamp_ns;
    low_run_ = 0;
  } else {
    ++low_run_;
    in_change_run_ = false;
  }
  if (high) {
    if (high_run_ == 0) {
      run_first_frame_ = frame.index;
      run_first_stamp_ns_ = frame.stamp_ns;
    }
    ++high_run_;
  } else {
    high_run_ = 0;
  }

  switch (state_) {
    case State::kIdle:
      if (high_run_ >= params_.start_frames) {
        ++segment_id_;
        any_task_ = true;
        // Hysteresis: the task extends back over the changes (above end_threshold) that led up to
        // the start.
        task_first_frame_ = std::min(run_first_frame_, change_run_first_frame_);
        task_start_stamp_ns_ = std::min(run_first_stamp_ns_, change_run_first_stamp_ns_);
        peak_ = m;
        state_ = State::kActive;
        out.events.push_back(event(EventKind::kTaskStarted, frame, m));
        if (!initial_requested_) {
          initial_requested_ = true;
          out.warning = "a task began before the scene was quiet for " +
                        std::to_string(params_.initial_settle_s) +
                        " s: no initial capture requested";
        }
      } else if (!initial_requested_ && !any_task_ && !changed &&
                 elapsed_ns(quiet_since_ns_, frame.stamp_ns) >=
                     seconds_to_ns(params_.initial_settle_s)) {
        initial_requested_ = true;
        out.captures.push_back({.purpose = CapturePurpose::kInitial, .segment_id = 0});
      }
      break;
    case State::kActive:
      peak_ = std::max(peak_, m);
      if (low_run_ >= params_.end_frames) {
        task_last_frame_ = std::max(before_change_frame_, task_first_frame_);
        task_end_stamp_ns_ = std::max(before_change_stamp_ns_, task_start_stamp_ns_);
        state_ = State::kSettling;
        out.events.push_back(event(EventKind::kTaskEnded, frame, m));
      }
      break;
    case State::kSettling:
      if (high_run_ >= params_.start_frames) {
        // The hand came back before the scene settled: the same task goes on.
        peak_ = std::max(peak_, m);
        state_ = State::kActive;
        out.events.push_back(event(EventKind::kTaskStarted, frame, m));
      } else if (!changed && elapsed_ns(quiet_since_ns_, frame.stamp_ns) >=
                                 seconds_to_ns(params_.settle_time_s)) {
        state_ = State::kIdle;
        out.events.push_back(event(EventKind::kSceneStable, frame, m));
        out.captures.push_back(
            {.purpose = CapturePurpose::kPostSegment, .segment_id = segment_id_});
      }
      break;
  }
}

}  // namespace apo::segmenter
