// The files McapWriter produces, checked byte by byte against the MCAP specification
// (mcap.dev/spec) by a walker written here from the specification alone: it shares no code with
// the reader (its own little-endian reads, its own bitwise CRC-32, the codec libraries called
// directly). Checked: both magics, the Header first, every record length (the records tile the
// file exactly), schemas and channels before their use, chunk CRCs and contents, the message
// indexes after each chunk, Data End and its CRC, the summary's grouping, the chunk indexes and
// statistics against the data, the summary offsets, the footer and the summary CRC.

#include <zstd.h>

#include <cstdint>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lz4frame.h>

#include "apo/recorder/crc32.hpp"
#include "fixtures.hpp"

namespace apo::recorder {
namespace {

using testing::TempDir;
using Bytes = std::vector<std::uint8_t>;

// CRC-32/ISO-HDLC, bit by bit, straight from the definition.
std::uint32_t reference_crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int bit = 0; bit < 8; ++bit) {
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
  }
  return crc ^ 0xFFFFFFFFu;
}

std::uint64_t le(const Bytes& b, std::size_t at, int n) {
  std::uint64_t v = 0;
  for (int i = 0; i < n; ++i) {
    v |= static_cast<std::uint64_t>(b.at(at + i)) << (8 * i);
  }
  return v;
}

std::string str(const Bytes& b, std::size_t& at) {
  const auto n = static_cast<std::size_t>(le(b, at, 4));
  std::string s(b.begin() + static_cast<long>(at + 4), b.begin() + static_cast<long>(at + 4 + n));
  at += 4 + n;
  return s;
}

struct Record {
  std::uint8_t opcode;
  std::size_t offset;  // of the opcode
  std::size_t content;
  std::size_t length;  // of the content
};

// Splits [begin, end) of `b` into records; fails the test unless they tile it exactly.
std::vector<Record> records(const Bytes& b, std::size_t begin, std::size_t end) {
  std::vector<Record> out;
  std::size_t at = begin;
  while (at < end) {
    EXPECT_LE(at + 9, end) << "record prefix at " << at << " runs past its section";
    if (at + 9 > end) {
      break;
    }
    const Record r{b[at], at, at + 9, static_cast<std::size_t>(le(b, at + 1, 8))};
    EXPECT_NE(r.opcode, 0) << "opcode 0 at " << at;
    EXPECT_LE(r.content + r.length, end) << "record at " << at << " runs past its section";
    if (r.content + r.length > end) {
      break;
    }
    out.push_back(r);
    at = r.content + r.length;
  }
  EXPECT_EQ(at, end);
  return out;
}

Bytes decompress_with(const std::string& compression, const Bytes& in, std::size_t size) {
  Bytes out(size);
  if (compression.empty()) {
    return in;
  }
  if (compression == "zstd") {
    EXPECT_EQ(ZSTD_decompress(out.data(), out.size(), in.data(), in.size()), size);
  } else if (compression == "lz4") {
    LZ4F_dctx* ctx = nullptr;
    LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION);
    std::size_t out_n = out.size();
    std::size_t in_n = in.size();
    EXPECT_EQ(LZ4F_decompress(ctx, out.data(), &out_n, in.data(), &in_n, nullptr), 0u);
    EXPECT_EQ(out_n, size);
    EXPECT_EQ(in_n, in.size());
    LZ4F_freeDecompressionContext(ctx);
  } else {
    ADD_FAILURE() << "unknown compression " << compression;
  }
  return out;
}

struct Written {
  std::map<std::uint16_t, std::uint64_t> messages_per_channel;
  std::uint64_t messages = 0;
  std::uint64_t min_time = UINT64_MAX;
  std::uint64_t max_time = 0;
  std::size_t metadata = 0;
};

// Walks a whole file; `found` receives what the chunks hold.
void walk(const Bytes& b, Written& found) {
  const std::uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  EXPECT_GE(b.size(), 16u + 9 + 20);
  EXPECT_EQ(std::memcmp(b.data(), magic, 8), 0) << "leading magic";
  EXPECT_EQ(std::memcmp(b.data() + b.size() - 8, magic, 8), 0) << "trailing magic";

  // Footer: the last record, fixed size.
  const std::size_t footer = b.size() - 8 - 29;
  EXPECT_EQ(b[footer], 0x02);
  EXPECT_EQ(le(b, footer + 1, 8), 20u);
  const std::size_t summary_start = le(b, footer + 9, 8);
  const std::size_t summary_offset_start = le(b, footer + 17, 8);
  const auto summary_crc = static_cast<std::uint32_t>(le(b, footer + 25, 4));

  // The file up to the summary: Header, data records, Data End.
  const auto data = records(b, 8, summary_start);
  EXPECT_EQ(data.front().opcode, 0x01) << "the Header comes first";
  EXPECT_EQ(data.back().opcode, 0x0F) << "the data section ends with Data End";
  const Record& data_end = data.back();
  EXPECT_EQ(data_end.length, 4u);
  EXPECT_EQ(le(b, data_end.content, 4), reference_crc32(b.data(), data_end.offset))
      << "data section CRC";

  std::vector<Record> chunks;
  std::map<std::size_t, std::map<std::uint16_t, std::size_t>> index_records;  // per chunk offset
  std::map<std::size_t, std::size_t> metadata;  // offset -> record length
  std::set<std::uint16_t> defined_schemas;
  std::set<std::uint16_t> defined_channels;
  std::map<std::size_t, std::set<std::uint16_t>> channels_defined_before;  // per chunk offset
  std::size_t last_chunk = 0;
  for (std::size_t i = 1; i + 1 < data.size(); ++i) {
    const Record& r = data[i];
    ASSERT_TRUE(r.opcode == 0x03 || r.opcode == 0x04 || r.opcode == 0x06 || r.opcode == 0x07 ||
                r.opcode == 0x0C)
        << "record " << int(r.opcode) << " at " << r.offset << " in the data section";
    if (r.opcode == 0x03) {
      defined_schemas.insert(static_cast<std::uint16_t>(le(b, r.content, 2)));
      last_chunk = 0;
      continue;
    }
    if (r.opcode == 0x04) {
      const auto schema = static_cast<std::uint16_t>(le(b, r.content + 2, 2));
      EXPECT_TRUE(schema == 0 || defined_schemas.contains(schema)) << "channel before its schema";
      defined_channels.insert(static_cast<std::uint16_t>(le(b, r.content, 2)));
      last_chunk = 0;
      continue;
    }
    if (r.opcode == 0x0C) {
      metadata[r.offset] = 9 + r.length;
      last_chunk = 0;
      continue;
    }
    if (r.opcode == 0x06) {
      channels_defined_before[r.offset] = defined_channels;
      chunks.push_back(r);
      last_chunk = r.offset;
      continue;
    }
    ASSERT_NE(last_chunk, 0u) << "message index before any chunk";
    index_records[last_chunk][static_cast<std::uint16_t>(le(b, r.content, 2))] = r.offset;
  }

  // Each chunk: CRC over the uncompressed records, records tile it, message indexes match.
  std::map<std::size_t,
           std::map<std::uint16_t, std::vector<std::pair<std::uint64_t, std::uint64_t>>>>
      expected_indexes;
  for (const Record& c : chunks) {
    std::size_t at = c.content;
    const std::uint64_t start = le(b, at, 8);
    const std::uint64_t end = le(b, at + 8, 8);
    const std::uint64_t size = le(b, at + 16, 8);
    const auto crc = static_cast<std::uint32_t>(le(b, at + 24, 4));
    at += 28;
    const std::string compression = str(b, at);
    const std::uint64_t records_size = le(b, at, 8);
    at += 8;
    EXPECT_EQ(at + records_size, c.content + c.length) << "chunk records field length";
    const Bytes compressed(b.begin() + static_cast<long>(at),
                           b.begin() + static_cast<long>(at + records_size));
    const Bytes inner = decompress_with(compression, compressed, size);
    ASSERT_EQ(inner.size(), size);
    EXPECT_EQ(crc, reference_crc32(inner.data(), inner.size())) << "chunk CRC at " << c.offset;
    std::uint64_t min_time = UINT64_MAX;
    std::uint64_t max_time = 0;
    for (const Record& r : records(inner, 0, inner.size())) {
      ASSERT_TRUE(r.opcode == 0x03 || r.opcode == 0x04 || r.opcode == 0x05)
          << "opcode " << int(r.opcode) << " inside a chunk";
      if (r.opcode != 0x05) {
        continue;
      }
      const auto channel = static_cast<std::uint16_t>(le(inner, r.content, 2));
      EXPECT_TRUE(channels_defined_before[c.offset].contains(channel))
          << "message on channel " << channel << " before its Channel record";
      const std::uint64_t log_time = le(inner, r.content + 6, 8);
      expected_indexes[c.offset][channel].emplace_back(log_time, r.offset);
      min_time = std::min(min_time, log_time);
      max_time = std::max(max_time, log_time);
      ++found.messages_per_channel[channel];
      ++found.messages;
      found.min_time = std::min(found.min_time, log_time);
      found.max_time = std::max(found.max_time, log_time);
    }
    EXPECT_EQ(start, min_time == UINT64_MAX ? 0 : min_time) << "chunk message_start_time";
    EXPECT_EQ(end, max_time) << "chunk message_end_time";
    // One message index per channel of the chunk, listing exactly its messages.
    EXPECT_EQ(index_records[c.offset].size(), expected_indexes[c.offset].size());
    for (const auto& [channel, offset] : index_records[c.offset]) {
      const std::size_t content = offset + 9;
      const std::size_t n = le(b, content + 2, 4);
      ASSERT_EQ(n % 16, 0u);
      std::vector<std::pair<std::uint64_t, std::uint64_t>> entries;
      for (std::size_t k = 0; k < n; k += 16) {
        entries.emplace_back(le(b, content + 6 + k, 8), le(b, content + 14 + k, 8));
      }
      EXPECT_EQ(entries, expected_indexes[c.offset][channel]) << "message index of " << channel;
    }
  }

  // Summary: grouped by opcode, then the summary offsets.
  ASSERT_EQ(summary_start, data_end.content + 4);
  ASSERT_GT(summary_offset_start, summary_start);
  const auto summary = records(b, summary_start, summary_offset_start);
  const auto offsets = records(b, summary_offset_start, footer);
  std::vector<std::tuple<std::uint8_t, std::size_t, std::size_t>> groups;  // opcode, start, len
  std::set<std::uint8_t> seen;
  for (const Record& r : summary) {
    ASSERT_TRUE(r.opcode == 0x03 || r.opcode == 0x04 || r.opcode == 0x08 || r.opcode == 0x0A ||
                r.opcode == 0x0B || r.opcode == 0x0D)
        << "opcode " << int(r.opcode) << " in the summary";
    if (groups.empty() || std::get<0>(groups.back()) != r.opcode) {
      EXPECT_TRUE(seen.insert(r.opcode).second) << "summary not grouped by opcode";
      groups.emplace_back(r.opcode, r.offset, 0);
    }
    std::get<2>(groups.back()) += 9 + r.length;
  }
  ASSERT_EQ(offsets.size(), groups.size());
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    EXPECT_EQ(offsets[i].opcode, 0x0E);
    EXPECT_EQ(b[offsets[i].content], std::get<0>(groups[i]));
    EXPECT_EQ(le(b, offsets[i].content + 1, 8), std::get<1>(groups[i]));
    EXPECT_EQ(le(b, offsets[i].content + 9, 8), std::get<2>(groups[i]));
  }
  EXPECT_EQ(summary_crc, reference_crc32(b.data() + summary_start, footer + 9 + 16 - summary_start))
      << "summary CRC";

  // Chunk indexes: one per chunk, in order, pointing at it and at its message indexes.
  std::size_t k = 0;
  int statistics = 0;
  std::size_t metadata_indexes = 0;
  for (const Record& r : summary) {
    if (r.opcode == 0x0B) {
      ++statistics;
      std::size_t at = r.content;
      EXPECT_EQ(le(b, at, 8), found.messages) << "statistics message_count";
      EXPECT_EQ(le(b, at + 18, 4), metadata.size()) << "statistics metadata_count";
      EXPECT_EQ(le(b, at + 22, 4), chunks.size()) << "statistics chunk_count";
      EXPECT_EQ(le(b, at + 26, 8), found.messages == 0 ? 0 : found.min_time);
      EXPECT_EQ(le(b, at + 34, 8), found.max_time);
      at += 42;
      const std::size_t n = le(b, at, 4);
      std::map<std::uint16_t, std::uint64_t> counts;
      for (std::size_t e = 0; e < n; e += 10) {
        counts[static_cast<std::uint16_t>(le(b, at + 4 + e, 2))] = le(b, at + 6 + e, 8);
      }
      for (const auto& [channel, count] : found.messages_per_channel) {
        EXPECT_EQ(counts[channel], count) << "channel " << channel;
      }
      continue;
    }
    if (r.opcode == 0x0D) {
      const std::size_t offset = le(b, r.content, 8);
      EXPECT_TRUE(metadata.contains(offset)) << "metadata index points at " << offset;
      EXPECT_EQ(le(b, r.content + 8, 8), metadata[offset]) << "metadata index length";
      ++metadata_indexes;
      continue;
    }
    if (r.opcode != 0x08) {
      continue;
    }
    ASSERT_LT(k, chunks.size());
    const Record& c = chunks[k++];
    std::size_t at = r.content;
    EXPECT_EQ(le(b, at + 16, 8), c.offset) << "chunk_start_offset";
    EXPECT_EQ(le(b, at + 24, 8), 9 + c.length) << "chunk_length";
    EXPECT_EQ(le(b, at, 8), le(b, c.content, 8)) << "message_start_time";
    EXPECT_EQ(le(b, at + 8, 8), le(b, c.content + 8, 8)) << "message_end_time";
    at += 32;
    const std::size_t map_length = le(b, at, 4);
    std::map<std::uint16_t, std::size_t> offsets_of;
    for (std::size_t e = 0; e < map_length; e += 10) {
      offsets_of[static_cast<std::uint16_t>(le(b, at + 4 + e, 2))] = le(b, at + 6 + e, 8);
    }
    EXPECT_EQ(offsets_of, index_records[c.offset]) << "message_index_offsets";
    at += 4 + map_length;
    std::size_t index_length = 0;
    for (const auto& [channel, offset] : index_records[c.offset]) {
      index_length += 9 + le(b, offset + 1, 8);
    }
    EXPECT_EQ(le(b, at, 8), index_length) << "message_index_length";
    at += 8;
    std::size_t chunk_at = c.content + 28;
    const std::string chunk_compression = str(b, chunk_at);
    EXPECT_EQ(str(b, at), chunk_compression);
    EXPECT_EQ(le(b, at, 8), le(b, chunk_at, 8)) << "compressed_size";
    EXPECT_EQ(le(b, at + 8, 8), le(b, c.content + 16, 8)) << "uncompressed_size";
  }
  EXPECT_EQ(k, chunks.size()) << "a chunk index per chunk";
  EXPECT_EQ(statistics, 1);
  EXPECT_EQ(metadata_indexes, metadata.size());
  found.metadata = metadata.size();
}

Written check_structure(const Bytes& b) {
  Written found;
  walk(b, found);
  return found;
}

class McapSpecTest : public ::testing::TestWithParam<Compression> {};

TEST(Crc32Test, MatchesTheStandardCheckValue) {
  const std::string text = "123456789";
  const auto* p = reinterpret_cast<const std::uint8_t*>(text.data());
  EXPECT_EQ(reference_crc32(p, text.size()), 0xCBF43926u);
  EXPECT_EQ(crc32({p, text.size()}), 0xCBF43926u);
  // Incremental.
  EXPECT_EQ(crc32({p + 4, 5}, crc32({p, 4})), 0xCBF43926u);
  EXPECT_EQ(crc32({}), 0u);
}

TEST_P(McapSpecTest, WrittenFileFollowsTheSpecification) {
  TempDir dir;
  const auto messages = testing::sample_messages(600);
  WriterOptions options;
  options.compression = GetParam();
  options.chunk_size = 16384;  // many chunks
  testing::write_file(dir / "a.mcap", messages, options);
  const Written found = check_structure(testing::read_bytes(dir / "a.mcap"));
  EXPECT_EQ(found.messages, messages.size());
  EXPECT_EQ(found.messages_per_channel.size(), 3u);
}

TEST_P(McapSpecTest, FileWithMetadataFollowsTheSpecification) {
  TempDir dir;
  WriterOptions options;
  options.compression = GetParam();
  {
    McapWriter w(dir / "m.mcap", options);
    const auto schema = w.add_schema("s", "omgidl", "struct S { long x; };");
    const auto channel = w.add_channel(schema, "/t", "cdr", {});
    const std::vector<std::uint8_t> data = {0, 1, 0, 0, 7, 0, 0, 0};
    w.write({channel, 1, 100, 90}, data);
    w.write_metadata({"recording", {{"host", "test"}}});
    w.write({channel, 2, 200, 190}, data);
    w.close();
  }
  const Written found = check_structure(testing::read_bytes(dir / "m.mcap"));
  EXPECT_EQ(found.messages, 2u);
  EXPECT_EQ(found.metadata, 1u);
}

TEST(McapSpecTest, EmptyRecordingFollowsTheSpecification) {
  TempDir dir;
  {
    McapWriter w(dir / "e.mcap");
    w.add_channel(w.add_schema("s", "omgidl", "struct S { long x; };"), "/t", "cdr", {});
    w.close();
  }
  const Written found = check_structure(testing::read_bytes(dir / "e.mcap"));
  EXPECT_EQ(found.messages, 0u);
}

INSTANTIATE_TEST_SUITE_P(Compressions, McapSpecTest,
                         ::testing::Values(Compression::kNone, Compression::kLz4,
                                           Compression::kZstd),
                         [](const auto& info) {
                           return std::string(info.param == Compression::kNone  ? "none"
                                              : info.param == Compression::kLz4 ? "lz4"
                                                                                : "zstd");
                         });

}  // namespace
}  // namespace apo::recorder
