#pragma once

// A linear scan of an MCAP file's data section, record by record and into every chunk: what the
// reader falls back to when a file has no summary, what reindex rebuilds a summary from, and
// what the checker compares the summary with. The scan never throws on bad content: it stops at
// the first incomplete record (a truncated file) and lists what is corrupt.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "apo/recorder/crc32.hpp"
#include "apo/recorder/mcap.hpp"
#include "input_file.hpp"

namespace apo::recorder {

// Largest chunk (uncompressed) the reader accepts: a bound against corrupt size fields.
inline constexpr std::uint64_t kMaxChunkBytes = std::uint64_t{1} << 32;

struct ScannedChunk {
  ChunkHeader header;  // as declared in the record
  // Offsets and lengths as found; times from the messages; message_index_offsets only when the
  // chunk's message indexes are complete and right.
  ChunkIndex index;
  // The message indexes the chunk's contents call for.
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> expected_indexes;
  // Channels whose message index record after the chunk was found (and right).
  std::set<std::uint16_t> indexes_found;
  std::uint64_t message_count = 0;
  bool corrupt = false;
  bool indexes_complete() const {
    return !corrupt && indexes_found.size() == expected_indexes.size();
  }
};

struct LooseMessage {
  std::uint64_t offset = 0;  // of the Message record
  std::uint64_t length = 0;  // of the whole record
  std::uint64_t log_time = 0;
  std::uint16_t channel_id = 0;
};

struct DataScan {
  Header header;
  std::uint64_t data_start = 0;  // first record after the Header
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<ScannedChunk> chunks;
  std::vector<LooseMessage> loose_messages;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  // Of the readable chunks and loose messages.
  Statistics statistics;

  bool found_data_end = false;
  std::uint64_t data_end_offset = 0;
  std::uint32_t stored_data_crc = 0;
  // End of the last complete record of the data section, and the CRC-32 of [0, good_end).
  std::uint64_t good_end = 0;
  std::uint32_t crc_to_good_end = 0;
  // Why the scan ended without a Data End record (truncation), if it did.
  std::optional<std::string> stop_reason;
  // Unreadable data: chunks with a CRC mismatch or undecodable records, records that make no
  // sense. Each names its offset.
  std::vector<std::string> problems;
  // Index records that disagree with the data, records out of place.
  std::vector<std::string> index_problems;
};

// Checks the leading magic and reads the Header record.
// @throws McapError naming the file when it is not MCAP or ends within the header.
Header read_file_start(const InputFile& file, std::uint64_t& data_start);

// Scans the data section of `file` (whose start read_file_start accepted).
DataScan scan_data_section(const InputFile& file);

// Walks the records of decompressed chunk contents: calls f(opcode, content offset, content).
// @throws McapError on a record that runs past the end.
template <class F>
void for_each_chunk_record(std::span<const std::uint8_t> records, std::uint64_t chunk_offset,
                           F&& f);

}  // namespace apo::recorder

#include "scan_inl.hpp"
