#include "apo/recorder/params.hpp"

#include <ctime>

#include "apo/common/params.hpp"

namespace apo::recorder {

RecorderParams recorder_params_from_json(const nlohmann::json& json, const std::string& source) {
  RecorderParams p;
  ParamReader r(json, source);
  std::string dir = p.output_directory.string();
  if (r.read("output_directory", dir)) {
    if (dir.empty()) {
      r.fail("output_directory", "must not be empty");
    }
    p.output_directory = dir;
  }
  if (r.read("file_prefix", p.file_prefix) &&
      (p.file_prefix.empty() || p.file_prefix.find('/') != std::string::npos)) {
    r.fail("file_prefix", "must be a non-empty file name without '/'");
  }
  r.read("topics", p.topics);
  std::string compression;
  if (r.read("compression", compression)) {
    const auto c = compression_from_string(compression);
    if (!c || compression.empty()) {
      r.fail("compression", "must be \"none\", \"lz4\" or \"zstd\", not \"" + compression + "\"");
    }
    p.compression = *c;
  }
  if (r.read("compression_level", p.compression_level) &&
      (p.compression_level < 0 || p.compression_level > 19)) {
    r.fail("compression_level", "must be in [0, 19] (0 = the codec's default)");
  }
  if (r.read("chunk_size_bytes", p.chunk_size_bytes) &&
      (p.chunk_size_bytes < 1024 || p.chunk_size_bytes > (std::uint64_t{1} << 30))) {
    r.fail("chunk_size_bytes", "must be in [1 KiB, 1 GiB]");
  }
  if (r.read("chunk_duration_s", p.chunk_duration_s) && !(p.chunk_duration_s > 0.0)) {
    r.fail("chunk_duration_s", "must be positive");
  }
  r.read("split_size_bytes", p.split_size_bytes);
  if (r.read("split_duration_s", p.split_duration_s) && !(p.split_duration_s >= 0.0)) {
    r.fail("split_duration_s", "must not be negative");
  }
  r.finish();
  return p;
}

std::filesystem::path resolve_output_directory(const std::filesystem::path& dir,
                                               const std::string& state_directory) {
  if (dir.is_absolute()) {
    return dir;
  }
  // systemd may list several state directories separated by ':'; the first is ours.
  const std::string base = state_directory.substr(0, state_directory.find(':'));
  return (base.empty() ? std::filesystem::current_path() : std::filesystem::path(base)) / dir;
}

std::filesystem::path recording_path(const std::filesystem::path& directory,
                                     const std::string& prefix, std::uint64_t now_ns) {
  const std::time_t seconds = static_cast<std::time_t>(now_ns / 1'000'000'000ULL);
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%d-%H%M%S", &utc);
  const std::string stem = prefix + "-" + stamp;
  std::filesystem::path path = directory / (stem + ".mcap");
  for (int n = 1; std::filesystem::exists(path); ++n) {
    path = directory / (stem + "-" + std::to_string(n) + ".mcap");
  }
  return path;
}

std::filesystem::path split_path(const std::filesystem::path& first, int n) {
  std::filesystem::path p = first;
  p.replace_filename(first.stem().string() + "_" + std::to_string(n) + first.extension().string());
  return p;
}

}  // namespace apo::recorder
