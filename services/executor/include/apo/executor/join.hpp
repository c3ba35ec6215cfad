#pragma once

/// The executor service's input join (DESIGN.md: "each stage joins its inputs by id"): for the
/// task of segment k, its plan, its transition (the observation to verify against) and the world
/// before it: WorldModel(k, pre), else WorldModel(k - 1, post), else for k = 1 the workcell's
/// initial scene. When none has come `pre_world_timeout` after the plan, the post world of k
/// stands in with the manipulated object put back where the transition says it was (or taken
/// out, if it came from the warehouse table). Whichever it is, the job's pre world has the poses
/// the classifier corrected (corrected_pre_world). A failed plan needs nothing else: it is handed
/// out at once (and rejected).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "apo/common/world_model.hpp"
#include "apo/executor/execution.hpp"
#include "apo/planner/plan.hpp"

namespace apo::executor {

/// The pre world rebuilt from the post world: the manipulated object at observation.X_WO_pre
/// if it was in the scene, else removed; phase pre, nothing marked manipulated.
WorldModel rebuilt_pre_world(const WorldModel& post, const Observation& observation);

/// `pre` (phase pre) with the observation's corrected poses: every object observation.world
/// lists at its corrected pose, the manipulated object at observation.X_WO_pre
/// (relation_classifier::corrected_world). Unchanged when observation.world is empty.
WorldModel corrected_pre_world(const WorldModel& pre, const Observation& observation);

class ExecutionJoin {
 public:
  using Clock = std::chrono::steady_clock;

  /// `max_segments`: older segments are forgotten beyond this many.
  ExecutionJoin(WorldModel initial_scene, Clock::duration pre_world_timeout,
                std::size_t max_segments = 4096);

  /// Stores (or replaces) the plan of `segment_id`, which arrived at `now`.
  void add_plan(std::uint64_t segment_id, planner::TaskPlan plan, Clock::time_point now);
  /// Stores (or replaces) the observation of `segment_id` (from its transition).
  void add_observation(std::uint64_t segment_id, Observation observation);
  /// Stores (or replaces) the world model of (world.segment_id, world.phase).
  void add_world(WorldModel world);

  /// The inputs of one execution.
  struct Job {
    std::uint64_t segment_id = 0;
    planner::TaskPlan plan;
    std::optional<Observation> observation;  // unset only for a failed plan
    WorldModel pre;
    /// Which world model served as pre: "pre 3", "post 2", "initial scene", "post 3 rebuilt (no
    /// pre world arrived)", or "none" for a failed plan without one.
    std::string pre_source;
  };

  /// The segments, ascending, whose inputs are complete and differ from those of the last job
  /// taken for them (a replaced input counts as different). Marks them taken.
  std::vector<Job> take_ready(Clock::time_point now);

 private:
  struct PlanEntry {
    planner::TaskPlan plan;
    Clock::time_point arrived;
    std::uint64_t version = 0;
  };
  struct ObservationEntry {
    Observation observation;
    std::uint64_t version = 0;
  };
  struct WorldEntry {
    WorldModel world;
    std::uint64_t version = 0;
  };
  using WorldKey = std::pair<std::uint64_t, WorldPhase>;
  // Versions of (plan, observation, pre) and which pre, as used by the last job of a segment.
  using Used = std::tuple<std::uint64_t, std::uint64_t, std::string, std::uint64_t>;

  void forget_old();

  WorldModel initial_scene_;
  Clock::duration pre_world_timeout_;
  std::size_t max_segments_;
  std::uint64_t next_version_ = 1;
  std::map<std::uint64_t, PlanEntry> plans_;
  std::map<std::uint64_t, ObservationEntry> observations_;
  std::map<WorldKey, WorldEntry> worlds_;
  std::map<std::uint64_t, Used> taken_;
};

}  // namespace apo::executor
