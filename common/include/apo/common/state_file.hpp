#pragma once

/// Small state files that let a service pick up where it was after a restart (`kill -9`, a
/// crash, the watchdog). A state file holds one JSON document and, optionally, a binary blob
/// (e.g. a range image), behind a header with their sizes and an FNV-1a 64 checksum:
///
///     APOSTATE 1 <json bytes> <blob bytes> <checksum, 16 hex digits>\n<json><blob>
///
/// It is written atomically (a temporary file beside it, then rename), so a kill at any moment
/// leaves either the old state or the new one. By default the data is not fsync'ed: a killed
/// process leaves what it wrote with the kernel, and leaving fsync out keeps the window between
/// publishing a sample and recording it to microseconds; after a power cut a torn file is
/// detected by its checksum and ignored. A file that is truncated, corrupt or of another
/// format is reported by load() and must be ignored (the service starts fresh).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace apo {

/// Where services keep their state: the first entry of $STATE_DIRECTORY (systemd sets it for
/// StateDirectory=; `apo launch` sets it to a directory of its run), or nullopt when it is unset
/// or empty (the service then recovers from DDS history only).
std::optional<std::filesystem::path> state_directory();

/// FNV-1a, 64 bits.
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t seed = 0xcbf29ce484222325ULL);

struct StateData {
  nlohmann::json state;
  std::string blob;
};

/// What load() found.
struct LoadedState {
  /// The state, when the file exists and is intact.
  std::optional<StateData> data;
  /// Empty when the file is intact or does not exist; else why it is ignored, naming the file.
  std::string error;
};

class StateFile {
 public:
  explicit StateFile(std::filesystem::path path) : path_(std::move(path)) {}

  const std::filesystem::path& path() const { return path_; }

  /// Reads the file. Never throws for a missing, unreadable, truncated or corrupt file: that is
  /// LoadedState::error.
  LoadedState load() const;

  /// Replaces the file atomically; creates its directory if needed. `durable`: fsync the data
  /// before the rename.
  /// @throws std::runtime_error naming the file if it cannot be written.
  void save(const nlohmann::json& state, std::string_view blob = {}, bool durable = false) const;

  /// Removes the file (no error if it does not exist).
  void remove() const;

 private:
  std::filesystem::path path_;
};

/// Parses the bytes of a state file (what load() does after reading it).
/// @throws std::runtime_error saying what is wrong.
StateData parse_state(std::string_view bytes);

/// The bytes save() writes.
std::string format_state(const nlohmann::json& state, std::string_view blob);

}  // namespace apo
