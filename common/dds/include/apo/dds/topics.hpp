#pragma once

/// The pipeline's topics: name, message type and QoS preset, in one table (DESIGN.md "Process
/// graph"). Stages, the CLI and tests all name topics through these constants.

#include <string_view>

#include "apo/dds/qos.hpp"
#include "apo/msg/types.hpp"

namespace apo::dds {

template <msg::Message T>
struct Topic {
  using Type = T;
  std::string_view name;
  QosPreset qos;
};

inline constexpr Topic<msg::Image> kCameraImage{"apo/camera/image", QosPreset::kSensorData};
inline constexpr Topic<msg::CaptureRequest> kCaptureRequest{"apo/camera/capture_request",
                                                            QosPreset::kCommand};
inline constexpr Topic<msg::RangeImage> kCameraRange{"apo/camera/range", QosPreset::kCapture};
inline constexpr Topic<msg::SegmentEvent> kSegmentEvent{"apo/segment/event", QosPreset::kState};
inline constexpr Topic<msg::WorldModel> kWorldModel{"apo/world/model", QosPreset::kState};
inline constexpr Topic<msg::RelationTransition> kRelationTransition{"apo/relation/transition",
                                                                    QosPreset::kState};
inline constexpr Topic<msg::TaskPlan> kTaskPlan{"apo/plan/task_plan", QosPreset::kState};
inline constexpr Topic<msg::ExecutionResult> kExecutionResult{"apo/execution/result",
                                                              QosPreset::kState};
inline constexpr Topic<msg::ServiceStatus> kStatus{"apo/status", QosPreset::kStatus};

/// Calls f(topic) for every topic of the table, in pipeline order.
template <class F>
void for_each_topic(F&& f) {
  f(kCameraImage);
  f(kCaptureRequest);
  f(kCameraRange);
  f(kSegmentEvent);
  f(kWorldModel);
  f(kRelationTransition);
  f(kTaskPlan);
  f(kExecutionResult);
  f(kStatus);
}

/// Calls f(topic) for the topic named `name`; false if there is none.
template <class F>
bool visit_topic(std::string_view name, F&& f) {
  bool found = false;
  for_each_topic([&](const auto& topic) {
    if (!found && topic.name == name) {
      found = true;
      f(topic);
    }
  });
  return found;
}

}  // namespace apo::dds
