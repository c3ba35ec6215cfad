#pragma once

// Encoding (whole records: opcode, length, content) and decoding (content only) of the MCAP
// records, shared by the writer, the reader, the checker and reindex.

#include <cstdint>
#include <span>
#include <vector>

#include "apo/recorder/mcap.hpp"
#include "bytes.hpp"

namespace apo::recorder::records {

void write(ByteWriter& w, const Header& r);
void write(ByteWriter& w, const Footer& r);
void write(ByteWriter& w, const Schema& r);
void write(ByteWriter& w, const Channel& r);
void write(ByteWriter& w, const MessageHeader& r, std::span<const std::uint8_t> data);
void write(ByteWriter& w, const MessageIndex& r);
void write(ByteWriter& w, const ChunkIndex& r);
void write(ByteWriter& w, const Statistics& r);
void write(ByteWriter& w, const Metadata& r);
void write(ByteWriter& w, const MetadataIndex& r);
void write(ByteWriter& w, const SummaryOffset& r);
void write_data_end(ByteWriter& w, std::uint32_t data_section_crc);
// The chunk record up to (and including) the u64 length of its records field; the records
// follow. Returns the size of that prefix.
void write_chunk_prefix(ByteWriter& w, const ChunkHeader& r);

Header read_header(ByteReader& r);
Footer read_footer(ByteReader& r);
Schema read_schema(ByteReader& r);
Channel read_channel(ByteReader& r);
// The fixed fields; r is left at the data.
MessageHeader read_message_header(ByteReader& r);
// The fixed fields and the records' size; r is left at the records.
ChunkHeader read_chunk_header(ByteReader& r);
MessageIndex read_message_index(ByteReader& r);
ChunkIndex read_chunk_index(ByteReader& r);
AttachmentIndex read_attachment_index(ByteReader& r);
Statistics read_statistics(ByteReader& r);
Metadata read_metadata(ByteReader& r);
MetadataIndex read_metadata_index(ByteReader& r);
SummaryOffset read_summary_offset(ByteReader& r);
std::uint32_t read_data_end(ByteReader& r);

}  // namespace apo::recorder::records
