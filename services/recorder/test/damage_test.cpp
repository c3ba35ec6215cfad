// Damaged files: a file cut off anywhere stays readable up to its last complete chunk and
// reindex restores it; CRC corruption, a corrupt summary and files that are not MCAP at all give
// a clear McapError, never a crash; random corruption never crashes the reader, the checker or
// reindex.

#include <filesystem>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "apo/recorder/check.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/reindex.hpp"
#include "fixtures.hpp"

namespace apo::recorder {
namespace {

using testing::TempDir;

std::uint64_t count_messages(const McapReader& reader) {
  std::uint64_t n = 0;
  reader.read_messages({}, [&](const MessageView&) {
    ++n;
    return true;
  });
  return n;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const McapError& e) {
    return e.what();
  }
  return "";
}

class TruncationTest : public ::testing::TestWithParam<Compression> {};

TEST_P(TruncationTest, ACutFileIsReadableToItsLastCompleteChunkAndReindexRestoresIt) {
  TempDir dir;
  WriterOptions options;
  options.compression = GetParam();
  options.chunk_size = 1500;
  const auto messages = testing::sample_messages(80);
  testing::write_file(dir / "full.mcap", messages, options);
  const auto full = testing::read_bytes(dir / "full.mcap");

  const McapReader intact(dir / "full.mcap");
  ASSERT_GE(intact.summary().chunk_indexes.size(), 5u);

  // Cut points: all of the first 200 bytes, around every chunk boundary, a stride, and all of
  // the last 100 bytes (inside the summary and footer). Reindex (which syncs the file to disk)
  // runs on every tenth of them.
  std::set<std::uint64_t> cuts;
  for (std::uint64_t i = 0; i < 200; ++i) {
    cuts.insert(i);
    cuts.insert(full.size() - 1 - i / 2);
  }
  for (const ChunkIndex& c : intact.summary().chunk_indexes) {
    const std::uint64_t end = c.chunk_start_offset + c.chunk_length;
    for (std::uint64_t d = 0; d < 12; ++d) {
      cuts.insert(end - d);
      cuts.insert(end + d);
      cuts.insert(c.chunk_start_offset + d);
    }
  }
  for (std::uint64_t i = 0; i < full.size(); i += 97) {
    cuts.insert(i);
  }
  std::uint64_t data_end = 0;
  {
    std::uint64_t summary_start = 0;
    for (int i = 7; i >= 0; --i) {
      summary_start = (summary_start << 8) | full[full.size() - 37 + 9 + i];
    }
    data_end = summary_start - 13;
  }
  int round = 0;
  std::uint64_t header_end = 8 + 9;
  header_end += 8 + intact.summary().header.library.size() + intact.summary().header.profile.size();

  std::uint64_t previous_count = 0;
  for (const std::uint64_t cut : cuts) {
    if (cut >= full.size()) {
      continue;
    }
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(full.size()));
    const auto path = dir / "cut.mcap";
    testing::write_bytes(path, std::vector<std::uint8_t>(
                                   full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut)));
    if (cut < header_end) {
      const std::string error = error_of([&] { McapReader r(path); });
      EXPECT_FALSE(error.empty());
      EXPECT_TRUE(error.find("truncated") != std::string::npos ||
                  error.find("not an MCAP file") != std::string::npos)
          << error;
      EXPECT_FALSE(error_of([&] { reindex(path); }).empty());
      continue;
    }
    std::uint64_t complete_chunks = 0;
    for (const ChunkIndex& c : intact.summary().chunk_indexes) {
      if (c.chunk_start_offset + c.chunk_length <= cut) {
        ++complete_chunks;
      }
    }
    std::uint64_t count = 0;
    {
      const McapReader reader(path);
      EXPECT_TRUE(reader.summary().truncated);
      EXPECT_FALSE(reader.summary().from_summary);
      EXPECT_FALSE(reader.summary().warnings.empty());
      EXPECT_EQ(reader.summary().chunk_indexes.size(), complete_chunks);
      count = count_messages(reader);
      EXPECT_EQ(count, reader.summary().statistics.message_count);
      EXPECT_GE(count, previous_count);  // more of the file, never fewer messages
      previous_count = count;
    }
    if (++round % 10 != 0) {
      continue;
    }
    const std::uint64_t expected = count;
    const ReindexReport report = reindex(path);
    EXPECT_EQ(report.was_truncated, cut < data_end + 13);
    EXPECT_TRUE(report.problems.empty()) << report.problems.front();
    EXPECT_EQ(report.messages, expected);
    EXPECT_TRUE(report.repaired()) << report.remaining.front();
    const CheckReport check = check_file(path);
    EXPECT_TRUE(check.ok()) << check.problems.front();
    const McapReader restored(path);
    EXPECT_TRUE(restored.summary().from_summary);
    EXPECT_FALSE(restored.summary().truncated);
    EXPECT_EQ(count_messages(restored), expected);
  }
  EXPECT_EQ(previous_count, messages.size()) << "a cut after the last chunk keeps them all";
}

INSTANTIATE_TEST_SUITE_P(Compressions, TruncationTest,
                         ::testing::Values(Compression::kNone, Compression::kZstd,
                                           Compression::kLz4),
                         [](const auto& info) {
                           const auto name = to_string(info.param);
                           return name.empty() ? std::string("none") : std::string(name);
                         });

TEST(DamageTest, ACrashedRecordingKeepsItsWrittenChunks) {
  TempDir dir;
  const auto messages = testing::sample_messages(100);
  WriterOptions options;
  options.chunk_size = 1 << 20;
  McapWriter w(dir / "live.mcap", options);
  const auto schema = w.add_schema("s", "omgidl", "struct S { long x; };");
  const auto channel = w.add_channel(schema, "/a", "cdr", {});
  for (int i = 0; i < 60; ++i) {
    w.write({channel, static_cast<std::uint32_t>(i), 1000u + i, 1000u + i}, messages[i].data);
    if (i % 20 == 19) {
      w.flush_chunk();  // what the recorder does every chunk_duration_s
    }
  }
  w.write({channel, 60, 2000, 2000}, messages[60].data);  // in memory only: lost in the crash
  // The "crash": the file as it is on disk now, while the writer is still open.
  std::filesystem::copy_file(dir / "live.mcap", dir / "crashed.mcap");
  {
    const McapReader reader(dir / "crashed.mcap");
    EXPECT_TRUE(reader.summary().truncated);
    EXPECT_EQ(count_messages(reader), 60u);
  }
  const ReindexReport report = reindex(dir / "crashed.mcap");
  EXPECT_EQ(report.chunks, 3u);
  EXPECT_EQ(report.messages, 60u);
  EXPECT_TRUE(report.repaired());
  EXPECT_TRUE(check_file(dir / "crashed.mcap").ok());
  EXPECT_EQ(count_messages(McapReader(dir / "crashed.mcap")), 60u);
  w.close();
}

TEST(DamageTest, FilesThatAreNotMcapGiveAClearError) {
  TempDir dir;
  const std::vector<std::pair<std::string, std::vector<std::uint8_t>>> files = {
      {"empty", {}},
      {"text", {'h', 'e', 'l', 'l', 'o', '\n'}},
      {"png", {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13}},
      {"version", {0x89, 'M', 'C', 'A', 'P', '1', '\r', '\n', 1, 0, 0, 0, 0, 0, 0, 0, 0}},
  };
  for (const auto& [name, bytes] : files) {
    const auto path = dir / name;
    testing::write_bytes(path, bytes);
    const std::string error = error_of([&] { McapReader r(path); });
    EXPECT_NE(error.find(path.string()), std::string::npos) << name << ": " << error;
    if (name == "version") {
      EXPECT_NE(error.find("version"), std::string::npos) << error;
    } else {
      EXPECT_NE(error.find("not an MCAP file"), std::string::npos) << name << ": " << error;
    }
    EXPECT_FALSE(error_of([&] { reindex(path); }).empty()) << name;
    EXPECT_FALSE(check_file(path).ok()) << name;
  }
  // The magic and nothing else, and a header cut short.
  testing::write_bytes(dir / "magic", {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  EXPECT_NE(error_of([&] { McapReader r(dir / "magic"); }).find("truncated"), std::string::npos);
  EXPECT_NE(error_of([&] { McapReader r(dir / "missing"); }).find("cannot open"),
            std::string::npos);
  EXPECT_NE(error_of([&] { McapReader r(dir.path()); }).find("not a regular file"),
            std::string::npos);
}

// Offset of the records of the first chunk (uncompressed) and of the summary.
struct Layout {
  std::uint64_t first_chunk_records;
  std::uint64_t summary_start;
  std::uint64_t data_end;
};

Layout layout(const std::filesystem::path& path) {
  const McapReader r(path);
  const ChunkIndex& c = r.summary().chunk_indexes.front();
  // opcode+length, three u64, a u32, the compression string, the u64 records length.
  const std::uint64_t records = c.chunk_start_offset + 9 + 24 + 4 + 4 + c.compression.size() + 8;
  const auto bytes = testing::read_bytes(path);
  const std::uint64_t footer = bytes.size() - 37;
  std::uint64_t summary = 0;
  for (int i = 7; i >= 0; --i) {
    summary = (summary << 8) | bytes[footer + 9 + i];
  }
  return {records, summary, summary - 13};
}

TEST(DamageTest, ACorruptChunkIsACrcErrorAndReindexLeavesItOut) {
  TempDir dir;
  WriterOptions options;
  options.compression = Compression::kNone;
  options.chunk_size = 2000;
  const auto messages = testing::sample_messages(100);
  testing::write_file(dir / "a.mcap", messages, options);
  auto bytes = testing::read_bytes(dir / "a.mcap");
  const Layout l = layout(dir / "a.mcap");
  bytes[l.first_chunk_records + 200] ^= 0x01;  // one bit, inside a message
  testing::write_bytes(dir / "a.mcap", bytes);

  const McapReader reader(dir / "a.mcap");  // the summary is intact
  const std::string error = error_of([&] { count_messages(reader); });
  EXPECT_NE(error.find("CRC mismatch"), std::string::npos) << error;
  EXPECT_NE(error.find("chunk at offset"), std::string::npos) << error;
  const CheckReport check = check_file(dir / "a.mcap");
  ASSERT_FALSE(check.ok());
  EXPECT_NE(check.problems.front().find("CRC"), std::string::npos) << check.problems.front();

  const std::uint64_t total = reader.summary().statistics.message_count;
  std::uint64_t in_first_chunk = 0;
  for (const auto& [channel, offset] :
       reader.summary().chunk_indexes.front().message_index_offsets) {
    (void)channel;
    const auto b = testing::read_bytes(dir / "a.mcap");
    std::uint64_t n = 0;
    for (int i = 3; i >= 0; --i) {
      n = (n << 8) | b[offset + 9 + 2 + i];
    }
    in_first_chunk += n / 16;
  }
  const ReindexReport report = reindex(dir / "a.mcap");
  ASSERT_FALSE(report.problems.empty());
  EXPECT_NE(report.problems.front().find("CRC mismatch"), std::string::npos);
  // The corrupt chunk is still in the data section: the file is readable but not sound, and the
  // report says so (apo bag reindex then exits 1).
  EXPECT_FALSE(report.repaired());
  const CheckReport after = check_file(dir / "a.mcap");
  EXPECT_EQ(report.remaining, after.problems);
  ASSERT_FALSE(after.ok());
  EXPECT_NE(after.problems.front().find("CRC mismatch"), std::string::npos)
      << after.problems.front();
  const McapReader repaired(dir / "a.mcap");
  EXPECT_EQ(count_messages(repaired), total - in_first_chunk);
  EXPECT_GT(in_first_chunk, 0u);
  EXPECT_EQ(repaired.summary().chunk_indexes.size(), reader.summary().chunk_indexes.size() - 1);
}

TEST(DamageTest, ACorruptCompressedChunkIsAClearError) {
  for (const Compression c : {Compression::kZstd, Compression::kLz4}) {
    TempDir dir;
    WriterOptions options;
    options.compression = c;
    testing::write_file(dir / "a.mcap", testing::sample_messages(100), options);
    auto bytes = testing::read_bytes(dir / "a.mcap");
    const Layout l = layout(dir / "a.mcap");
    for (int i = 0; i < 8; ++i) {
      bytes[l.first_chunk_records + 40 + i] ^= 0xA5;
    }
    testing::write_bytes(dir / "a.mcap", bytes);
    const McapReader reader(dir / "a.mcap");
    const std::string error = error_of([&] { count_messages(reader); });
    EXPECT_NE(error.find("chunk at offset"), std::string::npos) << error;
    EXPECT_FALSE(check_file(dir / "a.mcap").ok());
  }
}

TEST(DamageTest, ACorruptSummaryIsNamedAndReindexRebuildsIt) {
  TempDir dir;
  testing::write_file(dir / "a.mcap", testing::sample_messages(100));
  auto bytes = testing::read_bytes(dir / "a.mcap");
  const Layout l = layout(dir / "a.mcap");
  bytes[l.summary_start + 30] ^= 0x10;
  testing::write_bytes(dir / "a.mcap", bytes);
  const std::string error = error_of([&] { McapReader r(dir / "a.mcap"); });
  EXPECT_NE(error.find("summary CRC mismatch"), std::string::npos) << error;
  EXPECT_NE(error.find("reindex"), std::string::npos) << error;
  EXPECT_FALSE(check_file(dir / "a.mcap").ok());
  EXPECT_TRUE(reindex(dir / "a.mcap").repaired());
  EXPECT_TRUE(check_file(dir / "a.mcap").ok());
  EXPECT_EQ(count_messages(McapReader(dir / "a.mcap")), 100u);
}

TEST(DamageTest, AWrongDataSectionCrcIsFound) {
  TempDir dir;
  testing::write_file(dir / "a.mcap", testing::sample_messages(50));
  auto bytes = testing::read_bytes(dir / "a.mcap");
  const Layout l = layout(dir / "a.mcap");
  ASSERT_EQ(bytes[l.data_end], 0x0F);
  bytes[l.data_end + 9] ^= 0xFF;
  testing::write_bytes(dir / "a.mcap", bytes);
  const CheckReport check = check_file(dir / "a.mcap");
  ASSERT_EQ(check.problems.size(), 1u);
  EXPECT_NE(check.problems.front().find("data section CRC"), std::string::npos)
      << check.problems.front();
  // Reading does not need the data section CRC.
  EXPECT_EQ(count_messages(McapReader(dir / "a.mcap")), 50u);
}

TEST(DamageTest, RandomCorruptionNeverCrashes) {
  TempDir dir;
  WriterOptions options;
  options.chunk_size = 3000;
  testing::write_file(dir / "a.mcap", testing::sample_messages(120), options);
  const auto intact = testing::read_bytes(dir / "a.mcap");
  std::mt19937 rng(1234);
  for (int round = 0; round < 400; ++round) {
    auto bytes = intact;
    const int flips = 1 + static_cast<int>(rng() % 8);
    for (int i = 0; i < flips; ++i) {
      bytes[rng() % bytes.size()] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    }
    if (round % 3 == 0) {
      bytes.resize(rng() % bytes.size());
    }
    const auto path = dir / "fuzz.mcap";
    testing::write_bytes(path, bytes);
    SCOPED_TRACE("round " + std::to_string(round));
    try {
      const McapReader reader(path);
      count_messages(reader);
    } catch (const McapError&) {
    }
    check_file(path);
    try {
      reindex(path);
      const McapReader reader(path);
      count_messages(reader);
    } catch (const McapError&) {
    }
  }
}

}  // namespace
}  // namespace apo::recorder
