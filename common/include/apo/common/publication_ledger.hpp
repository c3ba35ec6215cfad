#pragma once

/// What a stage has published, per segment, so that a restarted stage neither redoes nor
/// republishes a segment it had finished. For each segment the ledger keeps two fingerprints:
/// of the inputs the output was made from, and of the output's content (header left out). A
/// stage that restarts recomputes from DDS history (its upstream writers keep every segment) and
/// consults the ledger:
///
///     if (ledger.done_from(segment, input)) return;          // finished before the restart
///     const Output out = compute(...);
///     if (ledger.published(segment, fingerprint(out))) return;  // same content: a duplicate
///     write(out);
///     ledger.record(segment, input, fingerprint(out));        // and saved
///
/// A segment whose inputs changed (a corrected transition) is computed again and published as
/// the same keyed instance with its new content.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "apo/common/state_file.hpp"

namespace apo {

class PublicationLedger {
 public:
  struct Entry {
    std::uint64_t input = 0;
    std::uint64_t output = 0;
  };

  explicit PublicationLedger(std::size_t max_segments = 4096) : max_segments_(max_segments) {}

  /// True if the last output published for `segment` has fingerprint `output`.
  bool published(std::uint64_t segment, std::uint64_t output) const;
  /// True if the last output of `segment` was made from inputs with fingerprint `input`.
  bool done_from(std::uint64_t segment, std::uint64_t input) const;
  /// Records a publication; the oldest segments are forgotten beyond max_segments.
  void record(std::uint64_t segment, std::uint64_t input, std::uint64_t output);

  std::size_t size() const { return entries_.size(); }
  const std::map<std::uint64_t, Entry>& entries() const { return entries_; }

  /// {"format": "apo-ledger/1", "segments": [[segment, input, output], ...]}
  nlohmann::json to_json() const;
  /// @throws std::runtime_error saying what is malformed.
  static PublicationLedger from_json(const nlohmann::json& j, std::size_t max_segments = 4096);

 private:
  std::size_t max_segments_;
  std::map<std::uint64_t, Entry> entries_;
};

/// A PublicationLedger kept in `<directory>/<name>.state` (StateFile): loaded at construction,
/// saved after every record(). Without a directory it lives in memory only.
class PersistentLedger {
 public:
  PersistentLedger(std::optional<std::filesystem::path> directory, const std::string& name);

  /// Why the file found at construction was ignored (empty if it was fine or absent).
  const std::string& load_error() const { return load_error_; }
  /// The file, if there is one.
  const std::optional<StateFile>& file() const { return file_; }

  bool published(std::uint64_t segment, std::uint64_t output) const {
    return ledger_.published(segment, output);
  }
  bool done_from(std::uint64_t segment, std::uint64_t input) const {
    return ledger_.done_from(segment, input);
  }
  /// Records and saves. @throws std::runtime_error if the file cannot be written.
  void record(std::uint64_t segment, std::uint64_t input, std::uint64_t output);
  const PublicationLedger& ledger() const { return ledger_; }

 private:
  std::optional<StateFile> file_;
  PublicationLedger ledger_;
  std::string load_error_;
};

}  // namespace apo
