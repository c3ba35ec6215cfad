#pragma once

/// The planner service's input join (DESIGN.md: "each stage joins its inputs by id"): for the
/// task of segment k, the transition of k, the post world model of k, and a pre world model:
/// WorldModel(k, pre), else WorldModel(k - 1, post), else for k = 1 the workcell's initial
/// scene. When no pre world has come `pre_world_timeout` after the transition, the post world
/// stands in (the environment is the same but for the manipulated object).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::planner {

class InputJoin {
 public:
  using Clock = std::chrono::steady_clock;

  /// `max_segments`: older segments are forgotten beyond this many (as the other stages' joins
  /// and the pipeline's durable topics, which keep 4096).
  InputJoin(WorldModel initial_scene, Clock::duration pre_world_timeout,
            std::size_t max_segments = 4096);

  /// Stores (or replaces) the transition of `segment_id`, which arrived at `now`.
  void add_transition(std::uint64_t segment_id, relation_classifier::Transition transition,
                      Clock::time_point now);
  /// Stores (or replaces) the world model of (world.segment_id, world.phase).
  void add_world(WorldModel world);

  /// Inputs of one plan; the pointers are valid until the next add_*.
  struct Job {
    std::uint64_t segment_id = 0;
    const relation_classifier::Transition* transition = nullptr;
    const WorldModel* pre = nullptr;
    const WorldModel* post = nullptr;
    /// Which world model served as pre: "pre 3", "post 2", "initial scene", "post 3 (no pre
    /// world arrived)".
    std::string pre_source;
  };

  /// The segments, ascending, whose inputs are complete and differ from those of the last job
  /// taken for them (a replaced input counts as different). Marks them taken.
  std::vector<Job> take_ready(Clock::time_point now);

 private:
  struct TransitionEntry {
    relation_classifier::Transition transition;
    Clock::time_point arrived;
    std::uint64_t version = 0;
  };
  struct WorldEntry {
    WorldModel world;
    std::uint64_t version = 0;
  };
  using WorldKey = std::pair<std::uint64_t, WorldPhase>;
  // Versions of (transition, post, pre) and which pre, as used by the last job of a segment.
  using Used = std::tuple<std::uint64_t, std::uint64_t, std::string, std::uint64_t>;

  // Drops the segments older than the newest max_segments_.
  void forget_old();

  WorldModel initial_scene_;
  Clock::duration pre_world_timeout_;
  std::size_t max_segments_;
  std::uint64_t next_version_ = 1;
  std::map<std::uint64_t, TransitionEntry> transitions_;
  std::map<WorldKey, WorldEntry> worlds_;
  std::map<std::uint64_t, Used> taken_;
};

}  // namespace apo::planner
