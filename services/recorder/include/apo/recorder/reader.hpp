#pragma once

/// Reads an MCAP file: its summary (from the summary section, or rebuilt by scanning the data
/// section when the file has none, e.g. a recording cut off by a crash), and its messages in
/// log-time order, chunk by chunk, verifying every chunk's CRC.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

struct FileSummary {
  std::string path;
  std::uint64_t file_size = 0;
  Header header;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  Statistics statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  /// True when all this came from the file's summary section; false when the data section was
  /// scanned because there is none.
  bool from_summary = false;
  /// The file ends before its Data End record or footer (a recording cut off).
  bool truncated = false;
  /// What a user should know: truncation, where the scan stopped.
  std::vector<std::string> warnings;

  /// The channel of `topic`, if any (the first one).
  const Channel* channel(std::string_view topic) const;
  const Schema* schema_of(const Channel& channel) const;
};

struct MessageView {
  const Channel& channel;
  const Schema* schema;  // nullptr for schema id 0
  MessageHeader header;
  std::span<const std::uint8_t> data;  // valid during the callback
};

struct ReadOptions {
  /// Topics to read; nullopt = all.
  std::optional<std::set<std::string>> topics;
  /// Inclusive log-time bounds, ns.
  std::uint64_t start_time = 0;
  std::uint64_t end_time = std::numeric_limits<std::uint64_t>::max();
};

class McapReader {
 public:
  /// Opens `path` and loads its summary.
  /// @throws McapError: not MCAP, truncated before the first record, a summary CRC mismatch, a
  /// malformed summary, or (without a summary) corrupt data found by the scan.
  explicit McapReader(const std::filesystem::path& path);
  ~McapReader();
  McapReader(const McapReader&) = delete;
  McapReader& operator=(const McapReader&) = delete;
  McapReader(McapReader&&) = delete;
  McapReader& operator=(McapReader&&) = delete;

  const FileSummary& summary() const { return summary_; }

  /// Calls f for every selected message in log-time order (equal times in file order) until f
  /// returns false.
  /// @throws McapError on a corrupt chunk (CRC mismatch, undecodable records).
  void read_messages(const ReadOptions& options,
                     const std::function<bool(const MessageView&)>& f) const;

  /// The Metadata record an index entry points at.
  Metadata read_metadata(const MetadataIndex& index) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  FileSummary summary_;
};

}  // namespace apo::recorder
