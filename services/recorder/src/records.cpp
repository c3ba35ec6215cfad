#include "records.hpp"

#include <cstdio>

namespace apo::recorder {

std::string opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return "Header";
    case Opcode::kFooter:
      return "Footer";
    case Opcode::kSchema:
      return "Schema";
    case Opcode::kChannel:
      return "Channel";
    case Opcode::kMessage:
      return "Message";
    case Opcode::kChunk:
      return "Chunk";
    case Opcode::kMessageIndex:
      return "MessageIndex";
    case Opcode::kChunkIndex:
      return "ChunkIndex";
    case Opcode::kAttachment:
      return "Attachment";
    case Opcode::kAttachmentIndex:
      return "AttachmentIndex";
    case Opcode::kStatistics:
      return "Statistics";
    case Opcode::kMetadata:
      return "Metadata";
    case Opcode::kMetadataIndex:
      return "MetadataIndex";
    case Opcode::kSummaryOffset:
      return "SummaryOffset";
    case Opcode::kDataEnd:
      return "DataEnd";
  }
  char text[8];
  std::snprintf(text, sizeof(text), "0x%02X", opcode);
  return text;
}

namespace records {

void write(ByteWriter& w, const Header& r) {
  const auto at = w.begin_record(Opcode::kHeader);
  w.string(r.profile);
  w.string(r.library);
  w.end_record(at);
}

void write(ByteWriter& w, const Footer& r) {
  const auto at = w.begin_record(Opcode::kFooter);
  w.u64(r.summary_start);
  w.u64(r.summary_offset_start);
  w.u32(r.summary_crc);
  w.end_record(at);
}

void write(ByteWriter& w, const Schema& r) {
  const auto at = w.begin_record(Opcode::kSchema);
  w.u16(r.id);
  w.string(r.name);
  w.string(r.encoding);
  w.string(r.data);  // u32-length-prefixed bytes: the same layout as a string
  w.end_record(at);
}

void write(ByteWriter& w, const Channel& r) {
  const auto at = w.begin_record(Opcode::kChannel);
  w.u16(r.id);
  w.u16(r.schema_id);
  w.string(r.topic);
  w.string(r.message_encoding);
  w.string_map(r.metadata);
  w.end_record(at);
}

void write(ByteWriter& w, const MessageHeader& r, std::span<const std::uint8_t> data) {
  w.u8(static_cast<std::uint8_t>(Opcode::kMessage));
  w.u64(kMessageHeaderSize + data.size());
  w.u16(r.channel_id);
  w.u32(r.sequence);
  w.u64(r.log_time);
  w.u64(r.publish_time);
  w.bytes(data);
}

void write(ByteWriter& w, const MessageIndex& r) {
  const auto at = w.begin_record(Opcode::kMessageIndex);
  w.u16(r.channel_id);
  w.u32(static_cast<std::uint32_t>(r.records.size() * 16));
  for (const auto& e : r.records) {
    w.u64(e.log_time);
    w.u64(e.offset);
  }
  w.end_record(at);
}

void write(ByteWriter& w, const ChunkIndex& r) {
  const auto at = w.begin_record(Opcode::kChunkIndex);
  w.u64(r.message_start_time);
  w.u64(r.message_end_time);
  w.u64(r.chunk_start_offset);
  w.u64(r.chunk_length);
  w.u16_u64_map(r.message_index_offsets);
  w.u64(r.message_index_length);
  w.string(r.compression);
  w.u64(r.compressed_size);
  w.u64(r.uncompressed_size);
  w.end_record(at);
}

void write(ByteWriter& w, const Statistics& r) {
  const auto at = w.begin_record(Opcode::kStatistics);
  w.u64(r.message_count);
  w.u16(r.schema_count);
  w.u32(r.channel_count);
  w.u32(r.attachment_count);
  w.u32(r.metadata_count);
  w.u32(r.chunk_count);
  w.u64(r.message_start_time);
  w.u64(r.message_end_time);
  w.u16_u64_map(r.channel_message_counts);
  w.end_record(at);
}

void write(ByteWriter& w, const Metadata& r) {
  const auto at = w.begin_record(Opcode::kMetadata);
  w.string(r.name);
  w.string_map(r.metadata);
  w.end_record(at);
}

void write(ByteWriter& w, const MetadataIndex& r) {
  const auto at = w.begin_record(Opcode::kMetadataIndex);
  w.u64(r.offset);
  w.u64(r.length);
  w.string(r.name);
  w.end_record(at);
}

void write(ByteWriter& w, const SummaryOffset& r) {
  const auto at = w.begin_record(Opcode::kSummaryOffset);
  w.u8(r.group_opcode);
  w.u64(r.group_start);
  w.u64(r.group_length);
  w.end_record(at);
}

void write_data_end(ByteWriter& w, std::uint32_t data_section_crc) {
  const auto at = w.begin_record(Opcode::kDataEnd);
  w.u32(data_section_crc);
  w.end_record(at);
}

void write_chunk_prefix(ByteWriter& w, const ChunkHeader& r) {
  w.u8(static_cast<std::uint8_t>(Opcode::kChunk));
  w.u64(8 + 8 + 8 + 4 + 4 + r.compression.size() + 8 + r.records_size);
  w.u64(r.message_start_time);
  w.u64(r.message_end_time);
  w.u64(r.uncompressed_size);
  w.u32(r.uncompressed_crc);
  w.string(r.compression);
  w.u64(r.records_size);
}

Header read_header(ByteReader& r) {
  Header h;
  h.profile = r.string();
  h.library = r.string();
  return h;
}

Footer read_footer(ByteReader& r) {
  Footer f;
  f.summary_start = r.u64();
  f.summary_offset_start = r.u64();
  f.summary_crc = r.u32();
  return f;
}

Schema read_schema(ByteReader& r) {
  Schema s;
  s.id = r.u16();
  s.name = r.string();
  s.encoding = r.string();
  s.data = r.string();
  return s;
}

Channel read_channel(ByteReader& r) {
  Channel c;
  c.id = r.u16();
  c.schema_id = r.u16();
  c.topic = r.string();
  c.message_encoding = r.string();
  c.metadata = r.string_map();
  return c;
}

MessageHeader read_message_header(ByteReader& r) {
  MessageHeader m;
  m.channel_id = r.u16();
  m.sequence = r.u32();
  m.log_time = r.u64();
  m.publish_time = r.u64();
  return m;
}

ChunkHeader read_chunk_header(ByteReader& r) {
  ChunkHeader c;
  c.message_start_time = r.u64();
  c.message_end_time = r.u64();
  c.uncompressed_size = r.u64();
  c.uncompressed_crc = r.u32();
  c.compression = r.string();
  c.records_size = r.u64();
  if (c.records_size != r.remaining()) {
    r.fail("records field declares " + std::to_string(c.records_size) + " bytes but " +
           std::to_string(r.remaining()) + " remain in the record");
  }
  return c;
}

MessageIndex read_message_index(ByteReader& r) {
  MessageIndex m;
  m.channel_id = r.u16();
  const std::uint32_t n = r.u32();
  if (n % 16 != 0) {
    r.fail("message index array length " + std::to_string(n) + " is not a multiple of 16");
  }
  ByteReader a(r.bytes(n), 0, "MessageIndex array");
  m.records.reserve(n / 16);
  while (!a.done()) {
    MessageIndexEntry e;
    e.log_time = a.u64();
    e.offset = a.u64();
    m.records.push_back(e);
  }
  return m;
}

ChunkIndex read_chunk_index(ByteReader& r) {
  ChunkIndex c;
  c.message_start_time = r.u64();
  c.message_end_time = r.u64();
  c.chunk_start_offset = r.u64();
  c.chunk_length = r.u64();
  c.message_index_offsets = r.u16_u64_map();
  c.message_index_length = r.u64();
  c.compression = r.string();
  c.compressed_size = r.u64();
  c.uncompressed_size = r.u64();
  return c;
}

AttachmentIndex read_attachment_index(ByteReader& r) {
  AttachmentIndex a;
  a.offset = r.u64();
  a.length = r.u64();
  a.log_time = r.u64();
  a.create_time = r.u64();
  a.data_size = r.u64();
  a.name = r.string();
  a.media_type = r.string();
  return a;
}

Statistics read_statistics(ByteReader& r) {
  Statistics s;
  s.message_count = r.u64();
  s.schema_count = r.u16();
  s.channel_count = r.u32();
  s.attachment_count = r.u32();
  s.metadata_count = r.u32();
  s.chunk_count = r.u32();
  s.message_start_time = r.u64();
  s.message_end_time = r.u64();
  s.channel_message_counts = r.u16_u64_map();
  return s;
}

Metadata read_metadata(ByteReader& r) {
  Metadata m;
  m.name = r.string();
  m.metadata = r.string_map();
  return m;
}

MetadataIndex read_metadata_index(ByteReader& r) {
  MetadataIndex m;
  m.offset = r.u64();
  m.length = r.u64();
  m.name = r.string();
  return m;
}

SummaryOffset read_summary_offset(ByteReader& r) {
  SummaryOffset s;
  s.group_opcode = r.u8();
  s.group_start = r.u64();
  s.group_length = r.u64();
  return s;
}

std::uint32_t read_data_end(ByteReader& r) { return r.u32(); }

}  // namespace records
}  // namespace apo::recorder
