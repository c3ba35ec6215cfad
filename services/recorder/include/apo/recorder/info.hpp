#pragma once

/// What `apo bag info` shows of a file: topics, types, message counts, time range, size,
/// compression, QoS, and whether the summary was read or rebuilt.

#include <string>

#include <nlohmann/json.hpp>

#include "apo/recorder/reader.hpp"

namespace apo::recorder {

/// A table in the style of `rosbag info`.
std::string format_info(const FileSummary& summary);

/// The same as JSON: {path, size_bytes, profile, library, messages, chunks, start_ns, end_ns,
/// duration_s, compression: {name: chunks}, compressed_bytes, uncompressed_bytes, from_summary,
/// truncated, warnings, channels: [{id, topic, type, encoding, schema_encoding, messages,
/// metadata}]}.
nlohmann::json info_json(const FileSummary& summary);

/// "12.3 MiB".
std::string format_bytes(std::uint64_t bytes);

/// "2024-05-01 12:00:00.123 UTC".
std::string format_time(std::uint64_t ns);

}  // namespace apo::recorder
