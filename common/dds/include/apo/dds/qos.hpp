#pragma once

/// The QoS presets of the pipeline (DESIGN.md "Process graph"). Every topic uses exactly one, on
/// both the writer and the reader side, so the two always match.

#include <string_view>

#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

namespace apo::dds {

enum class QosPreset {
  /// Camera frames: best effort, volatile, keep last 4. A late frame is worth less than the next.
  kSensorData,
  /// Range images: reliable, transient local, keep last 2 (the pre and post capture of the latest
  /// task), so a restarted recognizer still gets them.
  kCapture,
  /// Requests (capture requests): reliable, volatile, keep last 16.
  kCommand,
  /// Durable pipeline state keyed by segment (segment events, world models, transitions, plans,
  /// results): reliable, transient local, keep last 1 per instance, up to 4096 instances.
  kState,
  /// Heartbeats keyed by process: reliable, transient local, keep last 1 per instance, with an
  /// automatic liveliness lease of 1 s so a dead process is noticed within about a second.
  kStatus,
};

std::string_view to_string(QosPreset preset);

eprosima::fastdds::dds::DataWriterQos writer_qos(QosPreset preset);
eprosima::fastdds::dds::DataReaderQos reader_qos(QosPreset preset);

/// Liveliness lease of kStatus writers, seconds.
inline constexpr double kStatusLeaseS = 1.0;

}  // namespace apo::dds
