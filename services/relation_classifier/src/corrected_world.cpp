#include "apo/relation_classifier/corrected_world.hpp"

#include <map>
#include <string>

namespace apo::relation_classifier {

WorldModel corrected_world(const WorldModel& observed, const Transition& transition) {
  WorldModel world = observed;
  if (transition.world.empty()) {
    return world;
  }
  std::map<std::string, const CorrectedObject*, std::less<>> corrected;
  for (const CorrectedObject& o : transition.world) {
    corrected.emplace(o.instance_id, &o);
  }
  for (ObjectInstance& o : world.objects) {
    if (o.instance_id == transition.manipulated_instance_id) {
      o.X_WO = world.phase == WorldPhase::kPre ? transition.X_WO_pre : transition.X_WO_post;
    } else if (const auto it = corrected.find(o.instance_id); it != corrected.end()) {
      o.X_WO = it->second->X_WO;
    }
  }
  return world;
}

}  // namespace apo::relation_classifier
