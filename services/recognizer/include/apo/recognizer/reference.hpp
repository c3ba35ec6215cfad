#pragma once

/// What a recognizer needs to recognize the next task, kept across its restarts: the latest
/// capture it recognized (the initial one, or the post capture of the latest segment) and the
/// world it shows. apo/camera/range keeps only the last two captures, so a recognizer restarted
/// during task k would otherwise never get task k's pre capture back. The node saves it in a
/// StateFile ($STATE_DIRECTORY/recognizer.state: JSON plus the depth image as the blob) after
/// every segment, and a restarted recognizer starts from it.

#include <cstdint>
#include <string>

#include "apo/common/state_file.hpp"
#include "apo/common/world_model.hpp"
#include "apo/recognizer/fitter.hpp"

namespace apo::recognizer {

struct Reference {
  /// 0 for the initial capture, else the segment whose post capture this is.
  std::uint64_t segment_id = 0;
  std::uint64_t capture_id = 0;
  std::uint64_t stamp_ns = 0;
  DepthImage image;
  WorldModel world;
};

/// The state file's content: {"format": "apo-recognizer/1", "segment_id", "capture_id",
/// "stamp_ns", "intrinsics", "X_WS", "min_depth_m", "max_depth_m", "world"}, the depths as the
/// blob (little-endian float32, row-major).
StateData reference_to_state(const Reference& reference);

/// @throws std::runtime_error naming what is wrong (format, a missing key, a blob of the wrong
/// size, a world model that does not validate against `models`).
Reference reference_from_state(const StateData& state, const ModelLibrary& models);

/// What a restarted recognizer does with a capture of `segment_id` (0: the initial capture),
/// given the reference it restored (if any): false if the segment was finished before the
/// restart, so its world models are published already and must not be published again.
bool needs_recognition(std::uint64_t segment_id, const Reference* restored);

}  // namespace apo::recognizer
