#pragma once

/// A full structural check of an MCAP file against the specification: both magics, the Header
/// first, every record's length, every chunk's CRC and contents, the message indexes after each
/// chunk, the Data End CRC, the summary CRC, the summary's grouping, its Schemas, Channels, Chunk
/// Indexes and Statistics against the data, the Summary Offsets and the Footer.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace apo::recorder {

struct CheckReport {
  std::vector<std::string> problems;  // each names its offset
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  bool ok() const { return problems.empty(); }
};

/// Never throws on bad content (that is what the report is for); throws McapError only when the
/// file cannot be read at all.
CheckReport check_file(const std::filesystem::path& path);

}  // namespace apo::recorder
