#include "apo/relation_classifier/joiner.hpp"

#include <utility>

#include <nlohmann/json.hpp>

#include "apo/common/state_file.hpp"

namespace apo::relation_classifier {
namespace {

// What makes two world models the same input: their objects and the manipulated id.
nlohmann::json content(const WorldModel& world) {
  nlohmann::json j = world_model_to_json(world);
  j.erase("segment_id");
  j.erase("phase");
  return j;
}

}  // namespace

WorldModelJoiner::WorldModelJoiner(std::optional<WorldModel> initial_scene,
                                   std::size_t max_segments)
    : initial_scene_(std::move(initial_scene)), max_segments_(max_segments) {}

std::vector<JoinedSegment> WorldModelJoiner::add(WorldModel world, std::uint64_t stamp_ns) {
  const std::uint64_t k = world.segment_id;
  const bool is_post = world.phase == WorldPhase::kPost;
  if (is_post) {
    post_[k] = std::move(world);
    post_stamp_ns_[k] = stamp_ns;
  } else {
    pre_[k] = std::move(world);
  }
  std::vector<JoinedSegment> out;
  if (auto s = ready(k)) {
    out.push_back(std::move(*s));
  }
  if (is_post && pre_.count(k + 1) == 0) {
    if (auto s = ready(k + 1)) {
      out.push_back(std::move(*s));
    }
  }
  forget_old();
  return out;
}

std::size_t WorldModelJoiner::waiting() const {
  std::size_t n = 0;
  for (const auto& [k, post] : post_) {
    n += handed_out_.count(k) == 0 ? 1 : 0;
  }
  return n;
}

std::optional<JoinedSegment> WorldModelJoiner::ready(std::uint64_t segment_id) {
  const auto post = post_.find(segment_id);
  if (post == post_.end()) {
    return std::nullopt;
  }
  const WorldModel* pre = nullptr;
  if (const auto it = pre_.find(segment_id); it != pre_.end()) {
    pre = &it->second;
  } else if (const auto previous = post_.find(segment_id - 1);
             segment_id > 0 && previous != post_.end()) {
    pre = &previous->second;
  } else if (segment_id == 1 && initial_scene_) {
    pre = &*initial_scene_;
  }
  if (pre == nullptr) {
    return std::nullopt;
  }
  const std::uint64_t fingerprint =
      fnv1a64(content(post->second).dump(), fnv1a64(content(*pre).dump()));
  std::uint64_t& last = handed_out_[segment_id];
  if (last == fingerprint) {
    return std::nullopt;
  }
  last = fingerprint;
  JoinedSegment s;
  s.segment_id = segment_id;
  s.pre = *pre;
  s.pre.segment_id = segment_id;
  s.pre.phase = WorldPhase::kPre;
  s.post = post->second;
  s.post_stamp_ns = post_stamp_ns_[segment_id];
  return s;
}

void WorldModelJoiner::forget_old() {
  const auto trim = [&](auto& map) {
    while (map.size() > max_segments_) {
      map.erase(map.begin());
    }
  };
  trim(pre_);
  trim(post_);
  trim(post_stamp_ns_);
  trim(handed_out_);
}

}  // namespace apo::relation_classifier
