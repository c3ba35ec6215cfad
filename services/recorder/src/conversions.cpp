#include "conversions.hpp"

#include <algorithm>
#include <cstdlib>

#include "apo/dds/topics.hpp"
#include "apo/msg/json.hpp"

namespace apo::recorder {

namespace fdds = eprosima::fastdds::dds;

namespace {

constexpr dds::QosPreset kPresets[] = {dds::QosPreset::kSensorData, dds::QosPreset::kCapture,
                                       dds::QosPreset::kCommand, dds::QosPreset::kState,
                                       dds::QosPreset::kStatus};

std::string reliability_name(fdds::ReliabilityQosPolicyKind kind) {
  return kind == fdds::BEST_EFFORT_RELIABILITY_QOS ? "best_effort" : "reliable";
}

std::string durability_name(fdds::DurabilityQosPolicyKind kind) {
  switch (kind) {
    case fdds::VOLATILE_DURABILITY_QOS:
      return "volatile";
    case fdds::TRANSIENT_LOCAL_DURABILITY_QOS:
      return "transient_local";
    case fdds::TRANSIENT_DURABILITY_QOS:
      return "transient";
    case fdds::PERSISTENT_DURABILITY_QOS:
      return "persistent";
  }
  return "volatile";
}

std::string describe(const fdds::DataWriterQos& q) {
  return reliability_name(q.reliability().kind) + ", " + durability_name(q.durability().kind) +
         ", depth " + std::to_string(q.history().depth);
}

}  // namespace

std::vector<TopicSpec> pipeline_topics() {
  std::vector<TopicSpec> out;
  dds::for_each_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    typename msg::MessageTraits<T>::PubSubType type;
    out.push_back(
        {std::string(topic.name), msg::MessageTraits<T>::kName, topic.qos, type.m_isGetKeyDefined});
  });
  return out;
}

std::optional<TopicSpec> pipeline_topic(std::string_view name) {
  for (TopicSpec& t : pipeline_topics()) {
    if (t.name == name) {
      return std::move(t);
    }
  }
  return std::nullopt;
}

std::string pipeline_topic_names() {
  std::string names;
  for (const TopicSpec& t : pipeline_topics()) {
    names += (names.empty() ? "" : ", ") + t.name;
  }
  return names;
}

std::optional<dds::QosPreset> preset_from_string(std::string_view name) {
  for (const dds::QosPreset p : kPresets) {
    if (dds::to_string(p) == name) {
      return p;
    }
  }
  return std::nullopt;
}

StringMap channel_metadata(const TopicSpec& topic) {
  const fdds::DataWriterQos q = dds::writer_qos(topic.qos);
  return {{"qos_preset", std::string(dds::to_string(topic.qos))},
          {"reliability", reliability_name(q.reliability().kind)},
          {"durability", durability_name(q.durability().kind)},
          {"history_depth", std::to_string(q.history().depth)},
          {"keyed", topic.keyed ? "true" : "false"},
          {"dds_type", topic.type_name}};
}

fdds::DataWriterQos replay_writer_qos(const StringMap& metadata, std::string* description) {
  const auto get = [&](const char* key) -> std::string {
    const auto it = metadata.find(key);
    return it == metadata.end() ? "" : it->second;
  };
  if (const auto preset = preset_from_string(get("qos_preset"))) {
    fdds::DataWriterQos q = dds::writer_qos(*preset);
    if (description != nullptr) {
      *description = std::string(dds::to_string(*preset)) + " (" + describe(q) + ")";
    }
    return q;
  }
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind = get("reliability") == "best_effort" ? fdds::BEST_EFFORT_RELIABILITY_QOS
                                                             : fdds::RELIABLE_RELIABILITY_QOS;
  q.durability().kind = get("durability") == "transient_local"
                            ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS
                            : fdds::VOLATILE_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  const int depth = std::atoi(get("history_depth").c_str());
  q.history().depth = depth > 0 ? depth : 10;
  if (description != nullptr) {
    *description = describe(q);
  }
  return q;
}

fdds::DataWriterQos paced_writer_qos(const fdds::DataWriterQos& recorded, double max_blocking_s,
                                     std::string* description) {
  fdds::DataWriterQos q = recorded;
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(max_blocking_s);
  // Transient local even where the recording is volatile. Fast DDS 2.9's volatile keep-all
  // writer drops samples from its history as they are acknowledged, and a write waiting for
  // room then misses it: it waits out max_blocking_time although there is room, or fails at
  // once when the history emptied. A transient-local one keeps them until a write needs the
  // room. It still matches volatile readers (who get no history from it); transient-local
  // readers joining late get the last kPacedWindow samples per instance.
  q.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
  q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  q.history().depth = kPacedWindow;  // unused by keep all; kept consistent with the limits
  const int instances = std::max(q.resource_limits().max_instances, 1);
  q.resource_limits().max_instances = instances;
  q.resource_limits().max_samples_per_instance = kPacedWindow;
  q.resource_limits().max_samples = kPacedWindow * instances;
  q.resource_limits().allocated_samples = kPacedWindow;
  q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(kPacedHeartbeatS);
  if (description != nullptr) {
    *description += " -> reliable, transient_local, keep all (" + std::to_string(kPacedWindow) +
                    " unacknowledged" + (instances > 1 ? " per instance" : "") + ")";
  }
  return q;
}

fdds::DataReaderQos lossless_reader_qos(dds::QosPreset preset) {
  fdds::DataReaderQos q = dds::reader_qos(preset);
  q.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
  q.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
  // 0: no limit (the reader is drained by its owner; nothing is refused for want of room).
  q.resource_limits().max_samples = 0;
  q.resource_limits().max_instances = 0;
  q.resource_limits().max_samples_per_instance = 0;
  q.resource_limits().allocated_samples = 16;
  return q;
}

fdds::DataReaderQos recording_reader_qos(dds::QosPreset preset) {
  fdds::DataReaderQos q = dds::reader_qos(preset);
  const int depth = std::max(q.history().depth, kRecordingDepth);
  const int instances = std::max(q.resource_limits().max_instances, 1);
  q.history().depth = depth;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_samples = depth * instances;
  return q;
}

std::optional<nlohmann::json> cdr_to_json(std::string_view type_name,
                                          std::span<const std::uint8_t> bytes) {
  std::optional<nlohmann::json> out;
  dds::for_each_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    if (out || type_name != msg::MessageTraits<T>::kName) {
      return;
    }
    T sample;
    if (from_cdr(bytes, sample)) {
      out = msg::to_json(sample);
    }
  });
  return out;
}

}  // namespace apo::recorder
