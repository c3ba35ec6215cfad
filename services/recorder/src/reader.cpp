#include "apo/recorder/reader.hpp"

#include <algorithm>
#include <cstring>
#include <queue>

#include "apo/recorder/compression.hpp"
#include "apo/recorder/crc32.hpp"
#include "bytes.hpp"
#include "input_file.hpp"
#include "records.hpp"
#include "scan.hpp"

namespace apo::recorder {
namespace {

std::string hex(std::uint32_t v) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08X", v);
  return text;
}

// One source of messages in log-time order: a decompressed chunk, or the messages outside
// chunks.
struct Cursor {
  struct Entry {
    std::uint64_t log_time;
    std::uint64_t offset;  // in `records`, or in the file for loose messages
    std::uint64_t length;  // content length of the Message record
  };
  std::vector<std::uint8_t> records;
  std::vector<Entry> entries;
  std::size_t next = 0;
  std::uint64_t source_offset = 0;  // file offset, the tie-break between sources
  bool loose = false;

  const Entry& current() const { return entries[next]; }
  bool done() const { return next >= entries.size(); }
};

struct CursorLater {
  bool operator()(const Cursor* a, const Cursor* b) const {
    const auto& x = a->current();
    const auto& y = b->current();
    if (x.log_time != y.log_time) {
      return x.log_time > y.log_time;
    }
    if (a->source_offset != b->source_offset) {
      return a->source_offset > b->source_offset;
    }
    return x.offset > y.offset;
  }
};

}  // namespace

const Channel* FileSummary::channel(std::string_view topic) const {
  for (const auto& [id, c] : channels) {
    if (c.topic == topic) {
      return &c;
    }
  }
  return nullptr;
}

const Schema* FileSummary::schema_of(const Channel& c) const {
  const auto it = schemas.find(c.schema_id);
  return it == schemas.end() ? nullptr : &it->second;
}

struct McapReader::Impl {
  explicit Impl(const std::filesystem::path& path) : file(path) {}

  InputFile file;
  std::vector<LooseMessage> loose_messages;

  std::optional<Footer> read_footer(std::uint64_t data_start, std::uint64_t& footer_offset) const {
    const std::uint64_t size = file.size();
    if (size < data_start + kFooterAndMagicSize) {
      return std::nullopt;
    }
    footer_offset = size - kFooterAndMagicSize;
    const auto tail = file.read(footer_offset, kFooterAndMagicSize);
    if (std::memcmp(tail.data() + kFooterAndMagicSize - 8, kMagic.data(), 8) != 0 ||
        tail[0] != static_cast<std::uint8_t>(Opcode::kFooter) ||
        load_le(tail.data() + 1, 8) != kFooterContentSize) {
      return std::nullopt;
    }
    ByteReader r(std::span<const std::uint8_t>(tail).subspan(kRecordPrefixSize, 20), footer_offset,
                 file.name() + ": Footer");
    const Footer f = records::read_footer(r);
    if ((f.summary_start != 0 &&
         (f.summary_start < data_start || f.summary_start > footer_offset)) ||
        (f.summary_offset_start != 0 &&
         (f.summary_offset_start < f.summary_start || f.summary_offset_start > footer_offset))) {
      throw McapError(file.name() + ": malformed footer: summary_start " +
                      std::to_string(f.summary_start) + ", summary_offset_start " +
                      std::to_string(f.summary_offset_start) + " in a file of " +
                      std::to_string(size) + " bytes");
    }
    return f;
  }

  void load_summary(const Footer& footer, std::uint64_t footer_offset, FileSummary& s) const {
    const auto bytes = file.read(footer.summary_start, footer_offset - footer.summary_start);
    if (footer.summary_crc != 0) {
      // From the summary's start up to and including the footer's summary_offset_start.
      const auto footer_fields = file.read(footer_offset, kRecordPrefixSize + 16);
      const std::uint32_t crc = crc32(footer_fields, crc32(bytes));
      if (crc != footer.summary_crc) {
        throw McapError(file.name() + ": summary CRC mismatch (the footer says " +
                        hex(footer.summary_crc) + ", the summary's CRC-32 is " + hex(crc) +
                        "): the summary is corrupt; `apo bag reindex " + file.name() +
                        "` rebuilds it");
      }
    }
    bool have_statistics = false;
    std::uint64_t at = 0;
    const std::uint64_t summary_end =
        (footer.summary_offset_start != 0 ? footer.summary_offset_start : footer_offset) -
        footer.summary_start;
    while (at < summary_end) {
      const std::uint64_t offset = footer.summary_start + at;
      if (summary_end - at < kRecordPrefixSize) {
        throw McapError(file.name() + ": malformed summary: record prefix cut off at offset " +
                        std::to_string(offset));
      }
      const std::uint8_t opcode = bytes[at];
      const std::uint64_t length = load_le(bytes.data() + at + 1, 8);
      if (length > summary_end - at - kRecordPrefixSize) {
        throw McapError(file.name() + ": malformed summary: " + opcode_name(opcode) +
                        " record at offset " + std::to_string(offset) +
                        " runs past the summary section");
      }
      ByteReader r(std::span<const std::uint8_t>(bytes).subspan(at + kRecordPrefixSize, length),
                   offset, file.name() + ": " + opcode_name(opcode) + " record");
      switch (static_cast<Opcode>(opcode)) {
        case Opcode::kSchema: {
          Schema schema = records::read_schema(r);
          if (schema.id != 0) {
            s.schemas[schema.id] = std::move(schema);
          }
          break;
        }
        case Opcode::kChannel: {
          Channel channel = records::read_channel(r);
          s.channels[channel.id] = std::move(channel);
          break;
        }
        case Opcode::kChunkIndex: {
          ChunkIndex c = records::read_chunk_index(r);
          if (c.chunk_start_offset < 8 || c.chunk_length > footer.summary_start ||
              c.chunk_start_offset > footer.summary_start - c.chunk_length) {
            r.fail("points at a chunk outside the data section (offset " +
                   std::to_string(c.chunk_start_offset) + ", length " +
                   std::to_string(c.chunk_length) + ")");
          }
          s.chunk_indexes.push_back(std::move(c));
          break;
        }
        case Opcode::kAttachmentIndex:
          s.attachment_indexes.push_back(records::read_attachment_index(r));
          break;
        case Opcode::kMetadataIndex:
          s.metadata_indexes.push_back(records::read_metadata_index(r));
          break;
        case Opcode::kStatistics:
          s.statistics = records::read_statistics(r);
          have_statistics = true;
          break;
        default:
          break;  // summary offsets, and records of later versions of the format
      }
      at += kRecordPrefixSize + length;
    }
    for (const auto& [id, c] : s.channels) {
      if (c.schema_id != 0 && !s.schemas.contains(c.schema_id)) {
        throw McapError(file.name() + ": malformed summary: channel " + std::to_string(id) + " (" +
                        c.topic + ") refers to schema " + std::to_string(c.schema_id) +
                        ", which the summary does not have");
      }
    }
    if (!have_statistics) {
      s.warnings.push_back("the summary has no Statistics record: message counts are unknown");
    }
    s.from_summary = true;
  }

  void load_by_scanning(FileSummary& s, bool footer_found) {
    DataScan scan = scan_data_section(file);
    if (!scan.problems.empty()) {
      std::string text = file.name() + ": " + scan.problems.front();
      if (scan.problems.size() > 1) {
        text += " (and " + std::to_string(scan.problems.size() - 1) + " more problems)";
      }
      throw McapError(text + "; `apo bag reindex` indexes the readable chunks");
    }
    s.schemas = std::move(scan.schemas);
    s.channels = std::move(scan.channels);
    s.statistics = scan.statistics;
    for (const ScannedChunk& c : scan.chunks) {
      s.chunk_indexes.push_back(c.index);
    }
    s.metadata_indexes = std::move(scan.metadata_indexes);
    s.attachment_indexes = std::move(scan.attachment_indexes);
    loose_messages = std::move(scan.loose_messages);
    s.from_summary = false;
    if (!footer_found) {
      s.truncated = true;
      s.warnings.push_back(
          scan.found_data_end
              ? "the file ends after its data section, without a summary and footer (truncated)"
              : "no footer: the file is truncated (" + scan.stop_reason.value_or("?") +
                    "); everything up to the last complete chunk was read");
      s.warnings.push_back("the summary was rebuilt by scanning; `apo bag reindex " + file.name() +
                           "` writes it back");
    }
  }

  // Decompresses and verifies the chunk `index` points at and lists its selected messages.
  void load_chunk(const ChunkIndex& index, const std::set<std::uint16_t>& channels,
                  const ReadOptions& options, Cursor& cursor) const {
    const auto record = file.read(index.chunk_start_offset, index.chunk_length);
    const std::string where =
        file.name() + ": chunk at offset " + std::to_string(index.chunk_start_offset);
    if (record.size() < kRecordPrefixSize ||
        record[0] != static_cast<std::uint8_t>(Opcode::kChunk) ||
        load_le(record.data() + 1, 8) != index.chunk_length - kRecordPrefixSize) {
      throw McapError(where + ": the chunk index does not point at a Chunk record");
    }
    ByteReader r(std::span<const std::uint8_t>(record).subspan(kRecordPrefixSize),
                 index.chunk_start_offset, where);
    const ChunkHeader header = records::read_chunk_header(r);
    const auto compressed = r.rest();
    if (header.uncompressed_size > kMaxChunkBytes) {
      throw McapError(where + ": declares " + std::to_string(header.uncompressed_size) +
                      " uncompressed bytes");
    }
    try {
      decompress(header.compression, compressed, header.uncompressed_size, cursor.records);
    } catch (const McapError& e) {
      throw McapError(where + ": " + e.what());
    }
    if (header.uncompressed_crc != 0) {
      const std::uint32_t crc = crc32(cursor.records);
      if (crc != header.uncompressed_crc) {
        throw McapError(where + ": CRC mismatch (the chunk says " + hex(header.uncompressed_crc) +
                        ", its records' CRC-32 is " + hex(crc) + "): the file is corrupt");
      }
    }
    cursor.source_offset = index.chunk_start_offset;
    try {
      for_each_chunk_record(
          cursor.records, index.chunk_start_offset,
          [&](std::uint8_t opcode, std::uint64_t offset, std::span<const std::uint8_t> content) {
            if (opcode != static_cast<std::uint8_t>(Opcode::kMessage)) {
              return;
            }
            ByteReader m(content, offset, "Message record in chunk");
            const MessageHeader h = records::read_message_header(m);
            if (channels.contains(h.channel_id) && h.log_time >= options.start_time &&
                h.log_time <= options.end_time) {
              cursor.entries.push_back({h.log_time, offset, content.size()});
            }
          });
    } catch (const McapError& e) {
      throw McapError(file.name() + ": " + e.what());
    }
    std::stable_sort(cursor.entries.begin(), cursor.entries.end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  }
};

McapReader::McapReader(const std::filesystem::path& path) : impl_(std::make_unique<Impl>(path)) {
  summary_.path = impl_->file.name();
  summary_.file_size = impl_->file.size();
  std::uint64_t data_start = 0;
  summary_.header = read_file_start(impl_->file, data_start);
  std::uint64_t footer_offset = 0;
  const std::optional<Footer> footer = impl_->read_footer(data_start, footer_offset);
  if (footer && footer->summary_start != 0) {
    impl_->load_summary(*footer, footer_offset, summary_);
  } else {
    impl_->load_by_scanning(summary_, footer.has_value());
  }
}

McapReader::~McapReader() = default;

void McapReader::read_messages(const ReadOptions& options,
                               const std::function<bool(const MessageView&)>& f) const {
  std::set<std::uint16_t> channels;
  for (const auto& [id, c] : summary_.channels) {
    if (!options.topics || options.topics->contains(c.topic)) {
      channels.insert(id);
    }
  }
  if (channels.empty()) {
    return;
  }
  std::vector<const ChunkIndex*> chunks;
  for (const ChunkIndex& c : summary_.chunk_indexes) {
    if (c.message_end_time < options.start_time || c.message_start_time > options.end_time) {
      continue;
    }
    if (!c.message_index_offsets.empty() &&
        std::none_of(c.message_index_offsets.begin(), c.message_index_offsets.end(),
                     [&](const auto& e) { return channels.contains(e.first); })) {
      continue;
    }
    chunks.push_back(&c);
  }
  std::stable_sort(chunks.begin(), chunks.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
    return a->message_start_time != b->message_start_time
               ? a->message_start_time < b->message_start_time
               : a->chunk_start_offset < b->chunk_start_offset;
  });

  std::vector<std::unique_ptr<Cursor>> open;
  std::priority_queue<Cursor*, std::vector<Cursor*>, CursorLater> heap;
  // Messages outside chunks (files of other writers): one more source.
  if (!impl_->loose_messages.empty()) {
    auto loose = std::make_unique<Cursor>();
    loose->loose = true;
    for (const LooseMessage& m : impl_->loose_messages) {
      if (channels.contains(m.channel_id) && m.log_time >= options.start_time &&
          m.log_time <= options.end_time) {
        loose->entries.push_back({m.log_time, m.offset, m.length - kRecordPrefixSize});
      }
    }
    std::stable_sort(loose->entries.begin(), loose->entries.end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
    if (!loose->done()) {
      loose->source_offset = loose->entries.front().offset;
      heap.push(loose.get());
      open.push_back(std::move(loose));
    }
  }

  std::size_t next_chunk = 0;
  std::vector<std::uint8_t> loose_buffer;
  while (true) {
    // Open every chunk that may hold a message before the earliest one at hand.
    while (next_chunk < chunks.size() && (heap.empty() || chunks[next_chunk]->message_start_time <=
                                                              heap.top()->current().log_time)) {
      auto cursor = std::make_unique<Cursor>();
      impl_->load_chunk(*chunks[next_chunk], channels, options, *cursor);
      ++next_chunk;
      if (!cursor->done()) {
        heap.push(cursor.get());
        open.push_back(std::move(cursor));
      }
    }
    if (heap.empty()) {
      return;
    }
    Cursor* cursor = heap.top();
    heap.pop();
    const Cursor::Entry e = cursor->current();
    std::span<const std::uint8_t> content;
    if (cursor->loose) {
      loose_buffer = impl_->file.read(e.offset + kRecordPrefixSize, e.length);
      content = loose_buffer;
    } else {
      content = std::span<const std::uint8_t>(cursor->records)
                    .subspan(e.offset + kRecordPrefixSize, e.length);
    }
    ByteReader r(content, e.offset, "Message record");
    const MessageHeader header = records::read_message_header(r);
    const auto channel = summary_.channels.find(header.channel_id);
    if (channel == summary_.channels.end()) {
      throw McapError(impl_->file.name() + ": a message refers to channel " +
                      std::to_string(header.channel_id) + ", which the file does not define");
    }
    const MessageView view{channel->second, summary_.schema_of(channel->second), header, r.rest()};
    if (!f(view)) {
      return;
    }
    ++cursor->next;
    if (cursor->done()) {
      // Release the chunk's memory as soon as it is played out.
      cursor->records = {};
      cursor->entries = {};
    } else {
      heap.push(cursor);
    }
  }
}

Metadata McapReader::read_metadata(const MetadataIndex& index) const {
  const auto record = impl_->file.read(index.offset, index.length);
  if (record.size() < kRecordPrefixSize ||
      record[0] != static_cast<std::uint8_t>(Opcode::kMetadata)) {
    throw McapError(impl_->file.name() +
                    ": the metadata index does not point at a Metadata "
                    "record (offset " +
                    std::to_string(index.offset) + ")");
  }
  ByteReader r(std::span<const std::uint8_t>(record).subspan(kRecordPrefixSize), index.offset,
               impl_->file.name() + ": Metadata record");
  return records::read_metadata(r);
}

}  // namespace apo::recorder
