#include "apo/planner/join.hpp"

#include <algorithm>

namespace apo::planner {

InputJoin::InputJoin(WorldModel initial_scene, Clock::duration pre_world_timeout,
                     std::size_t max_segments)
    : initial_scene_(std::move(initial_scene)),
      pre_world_timeout_(pre_world_timeout),
      max_segments_(max_segments) {}

void InputJoin::add_transition(std::uint64_t segment_id, relation_classifier::Transition transition,
                               Clock::time_point now) {
  TransitionEntry& entry = transitions_[segment_id];
  if (entry.version == 0) {
    entry.arrived = now;
  }
  entry.transition = std::move(transition);
  entry.version = next_version_++;
  forget_old();
}

void InputJoin::add_world(WorldModel world) {
  WorldEntry& entry = worlds_[{world.segment_id, world.phase}];
  entry.world = std::move(world);
  entry.version = next_version_++;
  forget_old();
}

void InputJoin::forget_old() {
  std::uint64_t newest = 0;
  if (!transitions_.empty()) {
    newest = transitions_.rbegin()->first;
  }
  if (!worlds_.empty()) {
    newest = std::max(newest, worlds_.rbegin()->first.first);
  }
  if (newest <= max_segments_) {
    return;
  }
  const std::uint64_t oldest_kept = newest - max_segments_;
  std::erase_if(transitions_, [&](const auto& e) { return e.first < oldest_kept; });
  std::erase_if(worlds_, [&](const auto& e) { return e.first.first < oldest_kept; });
  std::erase_if(taken_, [&](const auto& e) { return e.first < oldest_kept; });
}

std::vector<InputJoin::Job> InputJoin::take_ready(Clock::time_point now) {
  std::vector<Job> jobs;
  for (const auto& [segment, t] : transitions_) {
    const auto post = worlds_.find({segment, WorldPhase::kPost});
    if (post == worlds_.end()) {
      continue;
    }
    Job job;
    job.segment_id = segment;
    job.transition = &t.transition;
    job.post = &post->second.world;
    std::uint64_t pre_version = 0;
    if (const auto pre = worlds_.find({segment, WorldPhase::kPre}); pre != worlds_.end()) {
      job.pre = &pre->second.world;
      job.pre_source = "pre " + std::to_string(segment);
      pre_version = pre->second.version;
    } else if (const auto before = worlds_.find({segment - 1, WorldPhase::kPost});
               segment > 1 && before != worlds_.end()) {
      job.pre = &before->second.world;
      job.pre_source = "post " + std::to_string(segment - 1);
      pre_version = before->second.version;
    } else if (segment == 1) {
      job.pre = &initial_scene_;
      job.pre_source = "initial scene";
    } else if (now - t.arrived >= pre_world_timeout_) {
      job.pre = job.post;
      job.pre_source = "post " + std::to_string(segment) + " (no pre world arrived)";
      pre_version = post->second.version;
    } else {
      continue;
    }
    const Used used{t.version, post->second.version, job.pre_source, pre_version};
    if (const auto last = taken_.find(segment); last != taken_.end() && last->second == used) {
      continue;
    }
    taken_[segment] = used;
    jobs.push_back(std::move(job));
  }
  return jobs;
}

}  // namespace apo::planner
