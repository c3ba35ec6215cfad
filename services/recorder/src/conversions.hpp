#pragma once

// Between the pipeline's topic table and QoS presets (apo_dds) and what a recording keeps of
// them: the channel metadata of each topic, and the QoS a recorded channel is recorded and
// replayed with.

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <nlohmann/json.hpp>

#include "apo/dds/qos.hpp"
#include "apo/msg/types.hpp"
#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

// One topic of the pipeline's table.
struct TopicSpec {
  std::string name;       // "apo/camera/image"
  std::string type_name;  // "apo::msg::Image"
  dds::QosPreset qos = dds::QosPreset::kState;
  bool keyed = false;
};

// The topic table, in pipeline order.
std::vector<TopicSpec> pipeline_topics();
std::optional<TopicSpec> pipeline_topic(std::string_view name);
// "apo/camera/image, apo/camera/capture_request, ..." for error messages.
std::string pipeline_topic_names();

std::optional<dds::QosPreset> preset_from_string(std::string_view name);

// The channel metadata of a recorded topic: qos_preset, reliability ("reliable",
// "best_effort"), durability ("volatile", "transient_local"), history_depth, keyed, dds_type.
StringMap channel_metadata(const TopicSpec& topic);

// The writer QoS to replay a channel with: its preset when the metadata names a known one, else
// reliability, durability and history_depth from the metadata (reliable, volatile, 10 by
// default). `description` receives e.g. "state (reliable, transient_local, depth 1)".
eprosima::fastdds::dds::DataWriterQos replay_writer_qos(const StringMap& metadata,
                                                        std::string* description = nullptr);

// `apo bag play --reliable`: `recorded` (a channel's replay_writer_qos) made lossless for
// readers that keep up: reliable, keep all, at most kPacedWindow unacknowledged samples per
// instance, so a write waits until the matched reliable readers acknowledged the oldest, at
// most `max_blocking_s` (then write() fails with a timeout); heartbeats every
// kPacedHeartbeatS so a waiting write is released without the default 3 s heartbeat period.
// Transient local (see the .cpp: Fast DDS 2.9's volatile keep-all writer can miss the room
// acknowledgements make; a transient-local writer matches volatile readers too); liveliness
// and instance limits stay as recorded. A best-effort reader matched to it still receives best
// effort. `description` (if given) gets " -> reliable, transient_local, keep all (8
// unacknowledged)" appended.
eprosima::fastdds::dds::DataWriterQos paced_writer_qos(
    const eprosima::fastdds::dds::DataWriterQos& recorded, double max_blocking_s,
    std::string* description = nullptr);
inline constexpr int kPacedWindow = 8;
inline constexpr double kPacedHeartbeatS = 0.05;

// A reader that wants everything of a topic of `preset` (benchmarks, tests, tools): reliable,
// keep all, the preset's durability and liveliness, no sample limits.
eprosima::fastdds::dds::DataReaderQos lossless_reader_qos(dds::QosPreset preset);

// The recorder's reader QoS for a preset: the preset's, with a history of at least
// kRecordingDepth samples per instance so a burst waits while a chunk is written.
eprosima::fastdds::dds::DataReaderQos recording_reader_qos(dds::QosPreset preset);
inline constexpr int kRecordingDepth = 16;

// The CDR bytes of `m` as its generated type puts them on the wire (encapsulation included).
template <msg::Message T>
std::vector<std::uint8_t> to_cdr(const T& m) {
  typename msg::MessageTraits<T>::PubSubType type;
  T copy = m;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) {
    throw std::runtime_error(std::string("cannot serialize a ") + msg::MessageTraits<T>::kName);
  }
  return {payload.data, payload.data + payload.length};
}

// Decodes CDR bytes with the generated type; false if they do not decode.
template <msg::Message T>
bool from_cdr(std::span<const std::uint8_t> bytes, T& out) {
  typename msg::MessageTraits<T>::PubSubType type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload;
  payload.data = const_cast<std::uint8_t*>(bytes.data());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  payload.max_size = payload.length;
  bool ok = false;
  try {
    ok = type.deserialize(&payload, &out);
  } catch (...) {
    ok = false;
  }
  payload.data = nullptr;  // borrowed
  return ok;
}

// The JSON form (apo/msg/json.hpp) of CDR bytes of the pipeline type `type_name`; nullopt if
// the type is not one of the pipeline's or the bytes do not decode.
std::optional<nlohmann::json> cdr_to_json(std::string_view type_name,
                                          std::span<const std::uint8_t> bytes);

}  // namespace apo::recorder
