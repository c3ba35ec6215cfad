#include "apo/recorder/writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <iostream>
#include <limits>

#include "bytes.hpp"
#include "records.hpp"
#include "summary.hpp"

namespace apo::recorder {

McapWriter::McapWriter(std::filesystem::path path, WriterOptions options)
    : path_(std::move(path)),
      options_(std::move(options)),
      compressor_(options_.compression, options_.compression_level) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw McapError(path_.string() + ": cannot create: " + std::strerror(errno));
  }
  scratch_.clear();
  ByteWriter w(scratch_);
  w.bytes(kMagic);
  records::write(w, Header{options_.profile, options_.library});
  write_bytes(scratch_);
}

McapWriter::~McapWriter() {
  if (fd_ < 0) {
    return;
  }
  try {
    close();
  } catch (const std::exception& e) {
    std::cerr << "[error] " << e.what() << '\n';
    ::close(fd_);
    fd_ = -1;
  }
}

void McapWriter::require_open() const {
  if (fd_ < 0) {
    throw McapError(path_.string() + ": the writer is closed");
  }
}

void McapWriter::write_bytes(std::span<const std::uint8_t> bytes) {
  const std::uint8_t* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) {
        continue;
      }
      const int error = errno;
      ::close(fd_);
      fd_ = -1;
      throw McapError(path_.string() + ": write failed at offset " + std::to_string(position_) +
                      ": " + std::strerror(error));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  data_crc_.update(bytes);
  position_ += bytes.size();
}

template <class Record>
void McapWriter::write_definition(const Record& r) {
  // Schemas and channels go straight into the data section, outside chunks: on disk at once,
  // before any chunk with their messages, and a chunk lost to corruption cannot take the
  // definitions of later chunks' channels with it.
  scratch_.clear();
  ByteWriter w(scratch_);
  records::write(w, r);
  write_bytes(scratch_);
}

std::uint16_t McapWriter::add_schema(std::string name, std::string encoding, std::string data) {
  require_open();
  if (schemas_.size() >= std::numeric_limits<std::uint16_t>::max() - 1) {
    throw McapError("too many schemas");
  }
  Schema s{static_cast<std::uint16_t>(schemas_.size() + 1), std::move(name), std::move(encoding),
           std::move(data)};
  write_definition(s);
  ++statistics_.schema_count;
  const std::uint16_t id = s.id;
  schemas_.emplace(id, std::move(s));
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string topic,
                                      std::string message_encoding, StringMap metadata) {
  require_open();
  if (schema_id != 0 && !schemas_.contains(schema_id)) {
    throw McapError("channel " + topic + ": unknown schema id " + std::to_string(schema_id));
  }
  if (channels_.size() >= std::numeric_limits<std::uint16_t>::max()) {
    throw McapError("too many channels");
  }
  // Channel ids start at 1 too: some tools treat 0 as "none".
  Channel c{static_cast<std::uint16_t>(channels_.size() + 1), schema_id, std::move(topic),
            std::move(message_encoding), std::move(metadata)};
  write_definition(c);
  ++statistics_.channel_count;
  statistics_.channel_message_counts[c.id] = 0;
  const std::uint16_t id = c.id;
  channels_.emplace(id, std::move(c));
  return id;
}

void McapWriter::write(const MessageHeader& message, std::span<const std::uint8_t> data) {
  require_open();
  if (!channels_.contains(message.channel_id)) {
    throw McapError("message on unknown channel id " + std::to_string(message.channel_id));
  }
  const std::uint64_t offset = chunk_records_.size();
  ByteWriter w(chunk_records_);
  records::write(w, message, data);
  chunk_message_indexes_[message.channel_id].push_back({message.log_time, offset});
  if (chunk_message_count_ == 0 || message.log_time < chunk_start_time_) {
    chunk_start_time_ = message.log_time;
  }
  if (chunk_message_count_ == 0 || message.log_time > chunk_end_time_) {
    chunk_end_time_ = message.log_time;
  }
  ++chunk_message_count_;
  if (statistics_.message_count == 0 || message.log_time < statistics_.message_start_time) {
    statistics_.message_start_time = message.log_time;
  }
  if (statistics_.message_count == 0 || message.log_time > statistics_.message_end_time) {
    statistics_.message_end_time = message.log_time;
  }
  ++statistics_.message_count;
  ++statistics_.channel_message_counts[message.channel_id];
  if (chunk_records_.size() >= options_.chunk_size) {
    flush_chunk();
  }
}

void McapWriter::write_metadata(const Metadata& metadata) {
  require_open();
  // Metadata records live outside chunks; the open chunk goes first so the file stays ordered.
  flush_chunk();
  scratch_.clear();
  ByteWriter w(scratch_);
  records::write(w, metadata);
  const MetadataIndex index{position_, scratch_.size(), metadata.name};
  write_bytes(scratch_);
  metadata_indexes_.push_back(index);
  ++statistics_.metadata_count;
}

void McapWriter::flush_chunk() {
  require_open();
  if (chunk_records_.empty()) {
    return;
  }
  ChunkHeader header;
  header.message_start_time = chunk_message_count_ == 0 ? 0 : chunk_start_time_;
  header.message_end_time = chunk_message_count_ == 0 ? 0 : chunk_end_time_;
  header.uncompressed_size = chunk_records_.size();
  header.uncompressed_crc = crc32(chunk_records_);
  std::span<const std::uint8_t> payload = chunk_records_;
  if (options_.compression != Compression::kNone) {
    compressor_.compress(chunk_records_, compressed_);
    // Incompressible records are stored as they are: smaller, and cheaper to read.
    if (compressed_.size() < chunk_records_.size()) {
      header.compression = std::string(to_string(options_.compression));
      payload = compressed_;
    }
  }
  header.records_size = payload.size();

  ChunkIndex index;
  index.message_start_time = header.message_start_time;
  index.message_end_time = header.message_end_time;
  index.chunk_start_offset = position_;
  index.compression = header.compression;
  index.compressed_size = payload.size();
  index.uncompressed_size = header.uncompressed_size;

  scratch_.clear();
  ByteWriter prefix(scratch_);
  records::write_chunk_prefix(prefix, header);
  index.chunk_length = scratch_.size() + payload.size();
  // The chunk and its message indexes go out in one piece: a crash leaves either all of a
  // chunk or a truncated last record, never a chunk without a prefix.
  scratch_.insert(scratch_.end(), payload.begin(), payload.end());
  const std::uint64_t indexes_start = position_ + scratch_.size();
  for (const auto& [channel_id, entries] : chunk_message_indexes_) {
    index.message_index_offsets[channel_id] = position_ + scratch_.size();
    records::write(prefix, MessageIndex{channel_id, entries});
  }
  index.message_index_length = position_ + scratch_.size() - indexes_start;
  write_bytes(scratch_);

  chunk_indexes_.push_back(std::move(index));
  ++statistics_.chunk_count;
  chunk_records_.clear();
  chunk_message_indexes_.clear();
  chunk_message_count_ = 0;
  // Large chunk buffers are kept for the next chunk; an outsized one is released.
  if (scratch_.capacity() > 4 * options_.chunk_size + (16 << 20)) {
    scratch_ = {};
    compressed_ = {};
  }
}

void McapWriter::close() {
  if (fd_ < 0) {
    return;
  }
  flush_chunk();
  scratch_.clear();
  ByteWriter w(scratch_);
  records::write_data_end(w, data_crc_.value());

  static const std::vector<AttachmentIndex> no_attachments;
  append_summary(
      scratch_, position_,
      {schemas_, channels_, statistics_, chunk_indexes_, no_attachments, metadata_indexes_});
  write_bytes(scratch_);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    throw McapError(path_.string() + ": close failed: " + std::strerror(errno));
  }
}

}  // namespace apo::recorder
