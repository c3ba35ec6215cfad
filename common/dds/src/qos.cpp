#include "apo/dds/qos.hpp"

namespace apo::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

struct Settings {
  fdds::ReliabilityQosPolicyKind reliability;
  fdds::DurabilityQosPolicyKind durability;
  int depth;
  int max_instances;
  bool liveliness_lease;
};

Settings settings(QosPreset preset) {
  switch (preset) {
    case QosPreset::kSensorData:
      return {fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 4, 1, false};
    case QosPreset::kCapture:
      return {fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 2, 1, false};
    case QosPreset::kCommand:
      return {fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 16, 1, false};
    case QosPreset::kState:
      return {fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1, 4096, false};
    case QosPreset::kStatus:
      return {fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1, 1024, true};
  }
  return {fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 1, 1, false};
}

template <class Qos>
void apply(const Settings& s, Qos& q) {
  q.reliability().kind = s.reliability;
  q.durability().kind = s.durability;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = s.depth;
  q.resource_limits().max_instances = s.max_instances;
  q.resource_limits().max_samples_per_instance = s.depth;
  q.resource_limits().max_samples = s.depth * s.max_instances;
  q.resource_limits().allocated_samples = s.depth;
  if (s.max_instances > 1) {
    // A history of many instances (one per segment, or per process) keeps a sample of each: its
    // payloads take the size of the sample, not the type's maximum (the default memory policy,
    // PREALLOCATED_WITH_REALLOC, reserves fastddsgen's bound for every sequence: 3 MB for an
    // ExecutionResult, 2.9 MB for a RelationTransition, 585 KB for a TaskPlan, 60 KB for a
    // WorldModel), so that a stage's memory does not grow by that with every task
    // (tests/supervision/soak: the executor grew by 3 MB per task).
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::DYNAMIC_RESERVE_MEMORY_MODE;
  }
  if (s.liveliness_lease) {
    q.liveliness().kind = fdds::AUTOMATIC_LIVELINESS_QOS;
    q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(kStatusLeaseS);
    q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(kStatusLeaseS / 4);
  }
}

}  // namespace

std::string_view to_string(QosPreset preset) {
  switch (preset) {
    case QosPreset::kSensorData:
      return "sensor_data";
    case QosPreset::kCapture:
      return "capture";
    case QosPreset::kCommand:
      return "command";
    case QosPreset::kState:
      return "state";
    case QosPreset::kStatus:
      return "status";
  }
  return "?";
}

fdds::DataWriterQos writer_qos(QosPreset preset) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  apply(settings(preset), q);
  // Synchronous publication: the sample is handed to the transport inside write(), which keeps
  // latency low; samples here are at most a few MB.
  q.publish_mode().kind = fdds::SYNCHRONOUS_PUBLISH_MODE;
  return q;
}

fdds::DataReaderQos reader_qos(QosPreset preset) {
  fdds::DataReaderQos q = fdds::DATAREADER_QOS_DEFAULT;
  apply(settings(preset), q);
  return q;
}

}  // namespace apo::dds
