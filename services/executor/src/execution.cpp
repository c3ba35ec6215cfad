#include "apo/executor/execution.hpp"

namespace apo::executor {

Observation observation_of(const relation_classifier::Transition& transition) {
  return Observation{.manipulated_instance_id = transition.manipulated_instance_id,
                     .relation = transition.post.relation,
                     .X_WO_pre = transition.X_WO_pre,
                     .X_WO_post = transition.X_WO_post,
                     .pre_in_scene = transition.pre_in_scene,
                     .world = transition.world};
}

std::string_view to_string(StepStatus status) {
  switch (status) {
    case StepStatus::kSucceeded:
      return "succeeded";
    case StepStatus::kFailed:
      return "failed";
    case StepStatus::kNotRun:
      return "not run";
  }
  return "?";
}

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::kVerified:
      return "verified";
    case Verdict::kFailed:
      return "failed";
    case Verdict::kRejected:
      return "rejected";
  }
  return "?";
}

}  // namespace apo::executor
