#pragma once

/// The generated APO message types (idl/*.idl, module apo::msg) and their TopicDataTypes, plus
/// compile-time traits tying each message type to its fastddsgen PubSubType.

#include "execution.h"
#include "executionPubSubTypes.h"
#include "plan.h"
#include "planPubSubTypes.h"
#include "relation.h"
#include "relationPubSubTypes.h"
#include "segment.h"
#include "segmentPubSubTypes.h"
#include "sensor.h"
#include "sensorPubSubTypes.h"
#include "status.h"
#include "statusPubSubTypes.h"
#include "world.h"
#include "worldPubSubTypes.h"

namespace apo::msg {

/// Maps a top-level message type to its generated TopicDataType. Only types that travel on a
/// topic have traits.
template <class T>
struct MessageTraits;

template <>
struct MessageTraits<Image> {
  using PubSubType = ImagePubSubType;
  static constexpr const char* kName = "apo::msg::Image";
};
template <>
struct MessageTraits<RangeImage> {
  using PubSubType = RangeImagePubSubType;
  static constexpr const char* kName = "apo::msg::RangeImage";
};
template <>
struct MessageTraits<CaptureRequest> {
  using PubSubType = CaptureRequestPubSubType;
  static constexpr const char* kName = "apo::msg::CaptureRequest";
};
template <>
struct MessageTraits<SegmentEvent> {
  using PubSubType = SegmentEventPubSubType;
  static constexpr const char* kName = "apo::msg::SegmentEvent";
};
template <>
struct MessageTraits<WorldModel> {
  using PubSubType = WorldModelPubSubType;
  static constexpr const char* kName = "apo::msg::WorldModel";
};
template <>
struct MessageTraits<RelationTransition> {
  using PubSubType = RelationTransitionPubSubType;
  static constexpr const char* kName = "apo::msg::RelationTransition";
};
template <>
struct MessageTraits<TaskPlan> {
  using PubSubType = TaskPlanPubSubType;
  static constexpr const char* kName = "apo::msg::TaskPlan";
};
template <>
struct MessageTraits<ExecutionResult> {
  using PubSubType = ExecutionResultPubSubType;
  static constexpr const char* kName = "apo::msg::ExecutionResult";
};
template <>
struct MessageTraits<ServiceStatus> {
  using PubSubType = ServiceStatusPubSubType;
  static constexpr const char* kName = "apo::msg::ServiceStatus";
};

/// True for the types that travel on a topic.
template <class T>
concept Message = requires {
  typename MessageTraits<T>::PubSubType;
};

}  // namespace apo::msg
