#pragma once

/// The world models the planner and the executor work in: the recognizer's world models with the
/// poses the relation classifier's fine localization corrected (Transition::world).

#include "apo/common/world_model.hpp"
#include "apo/relation_classifier/transition.hpp"

namespace apo::relation_classifier {

/// `observed` with every object that `transition.world` lists at its corrected pose, except the
/// manipulated object, which a pre world (phase kPre) gets at transition.X_WO_pre and a post
/// world at transition.X_WO_post when it holds it. Objects the transition does not list keep
/// their poses; nothing is added or removed. With an empty `transition.world`, `observed` is
/// returned unchanged.
WorldModel corrected_world(const WorldModel& observed, const Transition& transition);

}  // namespace apo::relation_classifier
