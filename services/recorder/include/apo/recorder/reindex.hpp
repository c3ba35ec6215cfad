#pragma once

/// Restores the summary of an MCAP file whose end is lost (a recording cut off by a crash) or
/// whose summary is corrupt: the data section is scanned, cut after its last complete record,
/// the message indexes of the last chunk are completed, and Data End, a new summary and the
/// footer are written. The file is changed in place, then checked (`check_file`): what the check
/// still finds is reported in `remaining`.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace apo::recorder {

struct ReindexReport {
  bool was_truncated = false;  // the file had no Data End record
  std::uint64_t old_size = 0;
  std::uint64_t new_size = 0;
  std::uint64_t bytes_dropped = 0;  // the incomplete record at the end, and the old summary
  std::uint64_t chunks = 0;         // chunks indexed
  std::uint64_t messages = 0;
  /// Chunks left out of the index because they are unreadable (CRC mismatch, ...), and other
  /// problems found; each names its offset.
  std::vector<std::string> problems;
  /// What `check_file` still finds in the rewritten file (a corrupt chunk stays in the data
  /// section: it is only left out of the index); empty when the file is now sound.
  std::vector<std::string> remaining;
  bool repaired() const { return remaining.empty(); }
};

/// @throws McapError if the file is not MCAP or ends within its header, or on an I/O error.
ReindexReport reindex(const std::filesystem::path& path);

}  // namespace apo::recorder
