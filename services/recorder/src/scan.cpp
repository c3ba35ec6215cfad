#include "scan.hpp"

#include <algorithm>
#include <cstring>

#include "apo/recorder/compression.hpp"
#include "records.hpp"

namespace apo::recorder {
namespace {

std::string at(std::uint64_t offset) { return " at offset " + std::to_string(offset); }

void add_message_stats(Statistics& s, std::uint16_t channel_id, std::uint64_t log_time) {
  if (s.message_count == 0 || log_time < s.message_start_time) {
    s.message_start_time = log_time;
  }
  if (s.message_count == 0 || log_time > s.message_end_time) {
    s.message_end_time = log_time;
  }
  ++s.message_count;
  ++s.channel_message_counts[channel_id];
}

class Scanner {
 public:
  Scanner(const InputFile& file, DataScan& scan) : file_(file), scan_(scan) {}

  void run() {
    std::uint64_t pos = scan_.data_start;
    // The bytes before the first data record count towards the data section CRC.
    crc_.update(file_.read(0, pos));
    scan_.good_end = pos;
    scan_.crc_to_good_end = crc_.value();
    const std::uint64_t size = file_.size();
    std::uint8_t prefix[kRecordPrefixSize];
    while (true) {
      if (pos == size) {
        scan_.stop_reason = "the file ends" + at(pos) + " without a Data End record (truncated)";
        break;
      }
      if (size - pos < kRecordPrefixSize) {
        scan_.stop_reason = "record prefix cut off" + at(pos) + " (truncated)";
        break;
      }
      file_.read(pos, prefix);
      const std::uint8_t opcode = prefix[0];
      const std::uint64_t length = load_le(prefix + 1, 8);
      if (opcode == 0) {
        scan_.stop_reason = "invalid opcode 0x00" + at(pos) + ": not a record";
        scan_.problems.push_back(*scan_.stop_reason);
        break;
      }
      if (length > size - pos - kRecordPrefixSize) {
        scan_.stop_reason = opcode_name(opcode) + " record" + at(pos) + " declares " +
                            std::to_string(length) + " bytes but the file ends after " +
                            std::to_string(size - pos - kRecordPrefixSize) + " (truncated)";
        break;
      }
      if (opcode == static_cast<std::uint8_t>(Opcode::kDataEnd)) {
        scan_.found_data_end = true;
        scan_.data_end_offset = pos;
        const auto content = file_.read(pos + kRecordPrefixSize, length);
        ByteReader r(content, pos, "DataEnd record");
        try {
          scan_.stored_data_crc = records::read_data_end(r);
        } catch (const McapError& e) {
          scan_.problems.push_back(e.what());
        }
        break;
      }
      record(opcode, pos, length, prefix);
      pos += kRecordPrefixSize + length;
      scan_.good_end = pos;
      scan_.crc_to_good_end = crc_.value();
    }
  }

 private:
  void record(std::uint8_t opcode, std::uint64_t pos, std::uint64_t length,
              std::span<const std::uint8_t> prefix) {
    crc_.update(prefix);
    const auto op = static_cast<Opcode>(opcode);
    const bool after_chunk = last_chunk_ != nullptr;
    if (op != Opcode::kMessageIndex) {
      last_chunk_ = nullptr;
    }
    if (op == Opcode::kAttachment || opcode > 0x0F) {
      // Possibly large and of no use for messages: streamed through the CRC only.
      skip(pos, length, op == Opcode::kAttachment);
      return;
    }
    content_ = file_.read(pos + kRecordPrefixSize, length);
    crc_.update(content_);
    const std::string what = opcode_name(opcode) + " record";
    try {
      ByteReader r(content_, pos, what);
      switch (op) {
        case Opcode::kChunk:
          chunk(r, pos, length);
          break;
        case Opcode::kMessageIndex:
          message_index(r, pos, length, after_chunk);
          break;
        case Opcode::kSchema:
          schema(records::read_schema(r), pos);
          break;
        case Opcode::kChannel:
          channel(records::read_channel(r), pos);
          break;
        case Opcode::kMessage: {
          const MessageHeader m = records::read_message_header(r);
          if (!scan_.channels.contains(m.channel_id)) {
            scan_.problems.push_back("Message" + at(pos) + " on channel " +
                                     std::to_string(m.channel_id) +
                                     ", which has no Channel record");
            break;
          }
          scan_.loose_messages.push_back(
              {pos, kRecordPrefixSize + length, m.log_time, m.channel_id});
          add_message_stats(scan_.statistics, m.channel_id, m.log_time);
          break;
        }
        case Opcode::kMetadata: {
          const Metadata m = records::read_metadata(r);
          scan_.metadata_indexes.push_back({pos, kRecordPrefixSize + length, m.name});
          ++scan_.statistics.metadata_count;
          break;
        }
        default:
          scan_.index_problems.push_back(what + at(pos) + " does not belong in the data section");
          break;
      }
    } catch (const McapError& e) {
      scan_.problems.push_back(e.what());
    }
  }

  void skip(std::uint64_t pos, std::uint64_t length, bool attachment) {
    constexpr std::uint64_t kPiece = 1 << 20;
    std::vector<std::uint8_t> head;
    for (std::uint64_t done = 0; done < length; done += kPiece) {
      const auto piece =
          file_.read(pos + kRecordPrefixSize + done, std::min(kPiece, length - done));
      crc_.update(piece);
      if (done == 0 && attachment) {
        head = piece;
      }
    }
    if (attachment) {
      try {
        // The index needs the name and sizes (in the first piece); the data itself is skipped.
        ByteReader r(head, pos, "Attachment record");
        AttachmentIndex a;
        a.offset = pos;
        a.length = kRecordPrefixSize + length;
        a.log_time = r.u64();
        a.create_time = r.u64();
        a.name = r.string();
        a.media_type = r.string();
        a.data_size = r.u64();
        scan_.attachment_indexes.push_back(a);
        ++scan_.statistics.attachment_count;
      } catch (const McapError& e) {
        scan_.problems.push_back(e.what());
      }
    }
  }

  void schema(Schema s, std::uint64_t pos) {
    if (s.id == 0) {
      return;  // invalid by the specification, and ignored
    }
    const auto [it, inserted] = scan_.schemas.emplace(s.id, s);
    if (!inserted && !(it->second == s)) {
      scan_.problems.push_back("Schema" + at(pos) + " redefines schema id " + std::to_string(s.id) +
                               " differently");
    } else if (inserted) {
      ++scan_.statistics.schema_count;
    }
  }

  void channel(Channel c, std::uint64_t pos) {
    if (c.schema_id != 0 && !scan_.schemas.contains(c.schema_id)) {
      scan_.problems.push_back("Channel" + at(pos) + " (" + c.topic + ") refers to schema " +
                               std::to_string(c.schema_id) + ", which is not defined before it");
    }
    const auto [it, inserted] = scan_.channels.emplace(c.id, c);
    if (!inserted && !(it->second == c)) {
      scan_.problems.push_back("Channel" + at(pos) + " redefines channel id " +
                               std::to_string(c.id) + " differently");
    } else if (inserted) {
      ++scan_.statistics.channel_count;
      scan_.statistics.channel_message_counts.emplace(c.id, 0);
    }
  }

  void chunk(ByteReader& r, std::uint64_t pos, std::uint64_t length) {
    ScannedChunk c;
    c.header = records::read_chunk_header(r);
    c.index.chunk_start_offset = pos;
    c.index.chunk_length = kRecordPrefixSize + length;
    c.index.compression = c.header.compression;
    c.index.compressed_size = c.header.records_size;
    c.index.uncompressed_size = c.header.uncompressed_size;
    const auto compressed = r.rest();
    try {
      if (c.header.uncompressed_size > kMaxChunkBytes) {
        throw McapError("declares " + std::to_string(c.header.uncompressed_size) +
                        " uncompressed bytes, more than a chunk may hold");
      }
      if (c.header.compression.empty()) {
        if (compressed.size() != c.header.uncompressed_size) {
          throw McapError("uncompressed chunk holds " + std::to_string(compressed.size()) +
                          " bytes but declares " + std::to_string(c.header.uncompressed_size));
        }
      } else {
        decompress(c.header.compression, compressed, c.header.uncompressed_size, records_);
      }
      const std::span<const std::uint8_t> records =
          c.header.compression.empty() ? compressed : std::span<const std::uint8_t>(records_);
      if (c.header.uncompressed_crc != 0 && crc32(records) != c.header.uncompressed_crc) {
        throw McapError("CRC mismatch: the records' CRC-32 is " + hex(crc32(records)) +
                        ", the chunk declares " + hex(c.header.uncompressed_crc));
      }
      // Schemas and channels of a corrupt chunk must not count: collect first, commit after.
      std::vector<std::pair<std::uint64_t, Schema>> schemas;
      std::vector<std::pair<std::uint64_t, Channel>> channels;
      std::vector<std::pair<std::uint16_t, std::uint64_t>> messages;
      for_each_chunk_record(
          records, pos,
          [&](std::uint8_t opcode, std::uint64_t offset, std::span<const std::uint8_t> content) {
            ByteReader inner(content, offset, opcode_name(opcode) + " record in chunk");
            switch (static_cast<Opcode>(opcode)) {
              case Opcode::kSchema:
                schemas.emplace_back(offset, records::read_schema(inner));
                break;
              case Opcode::kChannel:
                channels.emplace_back(offset, records::read_channel(inner));
                break;
              case Opcode::kMessage: {
                const MessageHeader m = records::read_message_header(inner);
                c.expected_indexes[m.channel_id].push_back({m.log_time, offset});
                messages.emplace_back(m.channel_id, m.log_time);
                break;
              }
              default:
                if (opcode < 0x80) {
                  throw McapError(opcode_name(opcode) + " record at byte " +
                                  std::to_string(offset) +
                                  " of the chunk's records does not belong in a chunk");
                }
            }
          });
      for (auto& [offset, s] : schemas) {
        schema(std::move(s), pos);
      }
      for (auto& [offset, ch] : channels) {
        channel(std::move(ch), pos);
      }
      for (const auto& [channel_id, log_time] : messages) {
        if (!scan_.channels.contains(channel_id)) {
          throw McapError("a message is on channel " + std::to_string(channel_id) +
                          ", which has no Channel record before it");
        }
      }
      for (const auto& [channel_id, log_time] : messages) {
        if (c.message_count == 0 || log_time < c.index.message_start_time) {
          c.index.message_start_time = log_time;
        }
        if (c.message_count == 0 || log_time > c.index.message_end_time) {
          c.index.message_end_time = log_time;
        }
        ++c.message_count;
        add_message_stats(scan_.statistics, channel_id, log_time);
      }
      if (c.index.message_start_time != c.header.message_start_time ||
          c.index.message_end_time != c.header.message_end_time) {
        scan_.index_problems.push_back("Chunk" + at(pos) + " declares message times [" +
                                       std::to_string(c.header.message_start_time) + ", " +
                                       std::to_string(c.header.message_end_time) +
                                       "] but its messages span [" +
                                       std::to_string(c.index.message_start_time) + ", " +
                                       std::to_string(c.index.message_end_time) + "]");
      }
      ++scan_.statistics.chunk_count;
    } catch (const McapError& e) {
      c.corrupt = true;
      scan_.problems.push_back("Chunk" + at(pos) + ": " + e.what());
    }
    scan_.chunks.push_back(std::move(c));
    last_chunk_ = &scan_.chunks.back();
  }

  void message_index(ByteReader& r, std::uint64_t pos, std::uint64_t length, bool after_chunk) {
    const MessageIndex m = records::read_message_index(r);
    if (!after_chunk) {
      scan_.index_problems.push_back("MessageIndex" + at(pos) + " does not follow a chunk");
      return;
    }
    ScannedChunk& c = *last_chunk_;
    c.index.message_index_length += kRecordPrefixSize + length;
    if (c.corrupt) {
      return;
    }
    const auto expected = c.expected_indexes.find(m.channel_id);
    if (expected == c.expected_indexes.end() || expected->second != m.records ||
        c.indexes_found.contains(m.channel_id)) {
      scan_.index_problems.push_back("MessageIndex" + at(pos) + " for channel " +
                                     std::to_string(m.channel_id) +
                                     " does not match the messages of the chunk at offset " +
                                     std::to_string(c.index.chunk_start_offset));
      return;
    }
    c.indexes_found.insert(m.channel_id);
    c.index.message_index_offsets[m.channel_id] = pos;
  }

  static std::string hex(std::uint32_t v) {
    char text[16];
    std::snprintf(text, sizeof(text), "0x%08X", v);
    return text;
  }

  const InputFile& file_;
  DataScan& scan_;
  Crc32 crc_;
  ScannedChunk* last_chunk_ = nullptr;
  std::vector<std::uint8_t> content_;
  std::vector<std::uint8_t> records_;
};

}  // namespace

Header read_file_start(const InputFile& file, std::uint64_t& data_start) {
  const std::uint64_t size = file.size();
  std::uint8_t magic[8] = {};
  const std::uint64_t n = std::min<std::uint64_t>(size, 8);
  file.read(0, std::span<std::uint8_t>(magic, n));
  if (std::memcmp(magic, kMagic.data(), n) != 0 || size == 0) {
    if (n >= 5 && std::memcmp(magic, kMagic.data(), 5) == 0) {
      throw McapError(file.name() + ": MCAP major version '" + std::string(1, char(magic[5])) +
                      "' is not supported (only '0')");
    }
    throw McapError(file.name() + ": not an MCAP file (it does not start with the MCAP magic)");
  }
  if (size < 8 + kRecordPrefixSize) {
    throw McapError(file.name() + ": truncated MCAP file: " + std::to_string(size) +
                    " bytes end before the Header record");
  }
  std::uint8_t prefix[kRecordPrefixSize];
  file.read(8, prefix);
  if (prefix[0] != static_cast<std::uint8_t>(Opcode::kHeader)) {
    throw McapError(file.name() + ": malformed MCAP file: the first record is " +
                    opcode_name(prefix[0]) + ", not a Header");
  }
  const std::uint64_t length = load_le(prefix + 1, 8);
  if (length > size - 8 - kRecordPrefixSize) {
    throw McapError(file.name() + ": truncated MCAP file: it ends within the Header record");
  }
  const auto content = file.read(8 + kRecordPrefixSize, length);
  ByteReader r(content, 8, file.name() + ": Header record");
  Header h = records::read_header(r);
  data_start = 8 + kRecordPrefixSize + length;
  return h;
}

DataScan scan_data_section(const InputFile& file) {
  DataScan scan;
  scan.header = read_file_start(file, scan.data_start);
  Scanner(file, scan).run();
  return scan;
}

}  // namespace apo::recorder
