#pragma once

/// Writes an indexed MCAP file: Schema and Channel records as they are added, Message records in
/// (optionally compressed) Chunks, each followed by one Message Index per channel; at close the
/// Data End record, a summary (Schemas, Channels, Statistics, Chunk Indexes, Metadata Indexes,
/// grouped by opcode), Summary Offsets and the Footer, all with CRCs. Every chunk goes to the file
/// whole as soon as it is complete, so a file cut off by a crash stays readable up to its last
/// complete chunk (and reindex() restores its summary).

#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "apo/recorder/compression.hpp"
#include "apo/recorder/crc32.hpp"
#include "apo/recorder/mcap.hpp"

namespace apo::recorder {

struct WriterOptions {
  Compression compression = Compression::kZstd;
  /// 0 = the codec's default fast level.
  int compression_level = 0;
  /// A chunk is closed once its uncompressed records reach this size.
  std::uint64_t chunk_size = 1 << 20;
  std::string profile;
  std::string library = "apo-recorder 0.1";
};

class McapWriter {
 public:
  /// Creates (or truncates) `path` and writes the magic and the Header.
  /// @throws McapError if the file cannot be created or written.
  explicit McapWriter(std::filesystem::path path, WriterOptions options = {});
  /// Closes the file if close() was not called; errors are printed, not thrown.
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;
  McapWriter(McapWriter&&) = delete;
  McapWriter& operator=(McapWriter&&) = delete;

  /// Ids start at 1. The record is written at once.
  std::uint16_t add_schema(std::string name, std::string encoding, std::string data);
  /// schema_id 0 = no schema. The record is written at once.
  std::uint16_t add_channel(std::uint16_t schema_id, std::string topic,
                            std::string message_encoding, StringMap metadata);

  /// Appends a message to the current chunk; writes the chunk once it is full.
  /// @throws McapError on an unknown channel or a write error.
  void write(const MessageHeader& message, std::span<const std::uint8_t> data);

  /// A Metadata record (outside chunks), indexed in the summary.
  void write_metadata(const Metadata& metadata);

  /// Writes the current chunk now (nothing if it is empty), e.g. to bound what a crash loses.
  void flush_chunk();

  /// Writes the last chunk, Data End, the summary and the footer, and closes the file.
  void close();

  bool is_open() const { return fd_ >= 0; }
  const std::filesystem::path& path() const { return path_; }
  /// Bytes in the file so far (the current chunk not included).
  std::uint64_t file_size() const { return position_; }
  /// Uncompressed bytes waiting in the current chunk.
  std::uint64_t chunk_bytes() const { return chunk_records_.size(); }
  /// Messages waiting in the current chunk.
  std::uint64_t chunk_messages() const { return chunk_message_count_; }
  const Statistics& statistics() const { return statistics_; }
  const std::map<std::uint16_t, Channel>& channels() const { return channels_; }

 private:
  void write_bytes(std::span<const std::uint8_t> bytes);
  template <class Record>
  void write_definition(const Record& r);
  void require_open() const;

  std::filesystem::path path_;
  WriterOptions options_;
  Compressor compressor_;
  int fd_ = -1;
  std::uint64_t position_ = 0;
  Crc32 data_crc_;

  std::map<std::uint16_t, Schema> schemas_;
  std::map<std::uint16_t, Channel> channels_;
  std::vector<ChunkIndex> chunk_indexes_;
  std::vector<MetadataIndex> metadata_indexes_;
  Statistics statistics_;

  // The open chunk.
  std::vector<std::uint8_t> chunk_records_;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> chunk_message_indexes_;
  std::uint64_t chunk_message_count_ = 0;
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;

  std::vector<std::uint8_t> compressed_;
  std::vector<std::uint8_t> scratch_;
};

}  // namespace apo::recorder
