#include "apo/executor/join.hpp"

#include <algorithm>

#include "apo/relation_classifier/corrected_world.hpp"

namespace apo::executor {

WorldModel rebuilt_pre_world(const WorldModel& post, const Observation& observation) {
  WorldModel pre = post;
  pre.phase = WorldPhase::kPre;
  pre.manipulated_instance_id.reset();
  const std::string& id = observation.manipulated_instance_id;
  if (observation.pre_in_scene) {
    if (ObjectInstance* o = pre.find(id)) {
      o->X_WO = observation.X_WO_pre;
    }
  } else {
    std::erase_if(pre.objects, [&](const ObjectInstance& o) { return o.instance_id == id; });
  }
  return pre;
}

WorldModel corrected_pre_world(const WorldModel& pre, const Observation& observation) {
  relation_classifier::Transition transition;
  transition.manipulated_instance_id = observation.manipulated_instance_id;
  transition.X_WO_pre = observation.X_WO_pre;
  transition.X_WO_post = observation.X_WO_post;
  transition.world = observation.world;
  WorldModel world = pre;
  world.phase = WorldPhase::kPre;
  return relation_classifier::corrected_world(world, transition);
}

ExecutionJoin::ExecutionJoin(WorldModel initial_scene, Clock::duration pre_world_timeout,
                             std::size_t max_segments)
    : initial_scene_(std::move(initial_scene)),
      pre_world_timeout_(pre_world_timeout),
      max_segments_(max_segments) {}

void ExecutionJoin::add_plan(std::uint64_t segment_id, planner::TaskPlan plan,
                             Clock::time_point now) {
  plans_[segment_id] = PlanEntry{std::move(plan), now, next_version_++};
  forget_old();
}

void ExecutionJoin::add_observation(std::uint64_t segment_id, Observation observation) {
  observations_[segment_id] = ObservationEntry{std::move(observation), next_version_++};
  forget_old();
}

void ExecutionJoin::add_world(WorldModel world) {
  const WorldKey key{world.segment_id, world.phase};
  worlds_[key] = WorldEntry{std::move(world), next_version_++};
  forget_old();
}

std::vector<ExecutionJoin::Job> ExecutionJoin::take_ready(Clock::time_point now) {
  std::vector<Job> jobs;
  for (const auto& [segment, entry] : plans_) {
    const ObservationEntry* observation = nullptr;
    const WorldEntry* pre = nullptr;
    std::string source;
    if (!entry.plan.ok()) {
      source = "none";  // rejected whatever else comes: only the plan counts
    } else {
      if (auto it = observations_.find(segment); it != observations_.end()) {
        observation = &it->second;
      } else {
        continue;
      }
      if (auto it = worlds_.find({segment, WorldPhase::kPre}); it != worlds_.end()) {
        pre = &it->second;
        source = "pre " + std::to_string(segment);
      } else if (auto previous = worlds_.find({segment - 1, WorldPhase::kPost});
                 segment > 1 && previous != worlds_.end()) {
        pre = &previous->second;
        source = "post " + std::to_string(segment - 1);
      } else if (segment == 1) {
        source = "initial scene";
      } else if (auto post = worlds_.find({segment, WorldPhase::kPost});
                 post != worlds_.end() && now - entry.arrived >= pre_world_timeout_) {
        pre = &post->second;
        source = "post " + std::to_string(segment) + " rebuilt (no pre world arrived)";
      } else {
        continue;
      }
    }
    const Used used{entry.version, observation != nullptr ? observation->version : 0, source,
                    pre != nullptr ? pre->version : 0};
    if (auto it = taken_.find(segment); it != taken_.end() && it->second == used) {
      continue;
    }
    taken_[segment] = used;

    Job job;
    job.segment_id = segment;
    job.plan = entry.plan;
    if (observation != nullptr) {
      job.observation = observation->observation;
    }
    if (source == "initial scene") {
      job.pre = initial_scene_;
    } else if (pre != nullptr && pre->world.phase == WorldPhase::kPost &&
               pre->world.segment_id == segment) {
      job.pre = rebuilt_pre_world(pre->world, *job.observation);
    } else if (pre != nullptr) {
      job.pre = pre->world;
    }
    job.pre.segment_id = segment;
    job.pre.phase = WorldPhase::kPre;
    job.pre.manipulated_instance_id.reset();
    if (job.observation) {
      job.pre = corrected_pre_world(job.pre, *job.observation);
    }
    job.pre_source = std::move(source);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

void ExecutionJoin::forget_old() {
  const auto newest = [&]() -> std::uint64_t {
    std::uint64_t n = 0;
    if (!plans_.empty()) {
      n = std::max(n, plans_.rbegin()->first);
    }
    if (!observations_.empty()) {
      n = std::max(n, observations_.rbegin()->first);
    }
    if (!worlds_.empty()) {
      n = std::max(n, worlds_.rbegin()->first.first);
    }
    return n;
  }();
  if (newest <= max_segments_) {
    return;
  }
  const std::uint64_t oldest_kept = newest - max_segments_;
  std::erase_if(plans_, [&](const auto& e) { return e.first < oldest_kept; });
  std::erase_if(observations_, [&](const auto& e) { return e.first < oldest_kept; });
  std::erase_if(worlds_, [&](const auto& e) { return e.first.first < oldest_kept; });
  std::erase_if(taken_, [&](const auto& e) { return e.first < oldest_kept; });
}

}  // namespace apo::executor
