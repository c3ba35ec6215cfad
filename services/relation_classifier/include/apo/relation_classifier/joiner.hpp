#pragma once

/// Joins the world models of the pipeline into (pre, post) pairs per segment, as the relation
/// classifier needs them: the pre world of segment k is WorldModel(k, pre) if one came, else
/// WorldModel(k - 1, post); for segment 1 without a pre world, the initial a priori scene. Each
/// distinct pair is handed out once, so duplicates and replays produce no new work.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "apo/common/world_model.hpp"

namespace apo::relation_classifier {

/// A segment whose pre and post worlds are known.
struct JoinedSegment {
  std::uint64_t segment_id = 0;
  WorldModel pre;
  WorldModel post;
  /// The stamp the post world came with (for the output's header).
  std::uint64_t post_stamp_ns = 0;
};

class WorldModelJoiner {
 public:
  /// `initial_scene`: the pre world of segment 1 when no pre world is published for it.
  /// `max_segments`: older segments are forgotten beyond this many.
  explicit WorldModelJoiner(std::optional<WorldModel> initial_scene = std::nullopt,
                            std::size_t max_segments = 4096);

  /// Adds a world model and returns the segments it completes or changes, ascending: its own
  /// segment if its post world is known, and for a post world also the next segment if that one
  /// waited for it. A pair already handed out with the same content (objects and manipulated
  /// id; headers and stamps do not count) is not handed out again.
  std::vector<JoinedSegment> add(WorldModel world, std::uint64_t stamp_ns = 0);

  /// Segments whose post world is waiting for its pre world.
  std::size_t waiting() const;

 private:
  std::optional<JoinedSegment> ready(std::uint64_t segment_id);
  void forget_old();

  std::optional<WorldModel> initial_scene_;
  std::size_t max_segments_;
  std::map<std::uint64_t, WorldModel> pre_;
  std::map<std::uint64_t, WorldModel> post_;
  std::map<std::uint64_t, std::uint64_t> post_stamp_ns_;
  // Fingerprints (fnv1a64) of the pre and post content last handed out per segment.
  std::map<std::uint64_t, std::uint64_t> handed_out_;
};

}  // namespace apo::relation_classifier
