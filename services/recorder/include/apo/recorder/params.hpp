#pragma once

/// The recorder's parameters (config/recorder.json for the apo-recorder service; `apo bag
/// record` fills the same struct from its command line), parsed in one place.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/recorder/compression.hpp"

namespace apo::recorder {

struct RecorderParams {
  /// Where recordings go. A relative path is taken relative to $STATE_DIRECTORY when systemd sets
  /// it (StateDirectory=apo: /var/lib/apo), else to the working directory.
  std::filesystem::path output_directory = "recordings";
  /// Files are named <prefix>-<UTC date>-<time>.mcap.
  std::string file_prefix = "apo";
  /// Topics to record; empty = every topic of the pipeline.
  std::vector<std::string> topics;
  Compression compression = Compression::kZstd;
  int compression_level = 0;
  /// A chunk is written once it holds this many (uncompressed) bytes...
  std::uint64_t chunk_size_bytes = 1 << 20;
  /// ... or once its first message is this old: a crash loses at most this much.
  double chunk_duration_s = 1.0;
  /// A new file is started when the current one reaches this size / age; 0 = never.
  std::uint64_t split_size_bytes = 0;
  double split_duration_s = 0.0;
};

/// Keys: output_directory, file_prefix, topics, compression ("none", "lz4", "zstd"),
/// compression_level, chunk_size_bytes, chunk_duration_s, split_size_bytes, split_duration_s.
/// @throws ParamError naming `source` and the key on a wrong type, a bad value or an unknown key.
RecorderParams recorder_params_from_json(const nlohmann::json& json, const std::string& source);

/// `dir` made absolute: relative to `state_directory` if that is not empty, else to the working
/// directory.
std::filesystem::path resolve_output_directory(const std::filesystem::path& dir,
                                               const std::string& state_directory);

/// <directory>/<prefix>-YYYYmmdd-HHMMSS.mcap for the UTC time `now_ns`, with -1, -2, ... added
/// when that file exists already.
std::filesystem::path recording_path(const std::filesystem::path& directory,
                                     const std::string& prefix, std::uint64_t now_ns);

/// The n-th file (n >= 1) of a split recording whose first file is `first`: a.mcap -> a_1.mcap.
std::filesystem::path split_path(const std::filesystem::path& first, int n);

}  // namespace apo::recorder
