// check_file: a written file passes; index records that disagree with the data are found.

#include "apo/recorder/check.hpp"

#include <gtest/gtest.h>

#include "apo/recorder/reader.hpp"
#include "fixtures.hpp"

namespace apo::recorder {
namespace {

using testing::TempDir;

TEST(CheckTest, WrittenFilesPass) {
  TempDir dir;
  for (const Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    WriterOptions options;
    options.compression = c;
    options.chunk_size = 5000;
    testing::write_file(dir / "a.mcap", testing::sample_messages(300), options);
    const CheckReport report = check_file(dir / "a.mcap");
    EXPECT_TRUE(report.ok()) << report.problems.front();
    EXPECT_EQ(report.messages, 300u);
    EXPECT_GT(report.chunks, 5u);
  }
}

TEST(CheckTest, AMessageIndexThatDisagreesIsFound) {
  TempDir dir;
  WriterOptions options;
  options.compression = Compression::kNone;
  testing::write_file(dir / "a.mcap", testing::sample_messages(20), options);
  std::uint64_t index_offset = 0;
  {
    const McapReader r(dir / "a.mcap");
    index_offset = r.summary().chunk_indexes.front().message_index_offsets.begin()->second;
  }
  auto bytes = testing::read_bytes(dir / "a.mcap");
  // The first entry's log time: opcode, length, channel id, array length, then the entry.
  bytes[index_offset + 9 + 2 + 4] ^= 0x01;
  testing::write_bytes(dir / "a.mcap", bytes);
  const CheckReport report = check_file(dir / "a.mcap");
  ASSERT_FALSE(report.ok());
  EXPECT_NE(report.problems.front().find("MessageIndex at offset " + std::to_string(index_offset)),
            std::string::npos)
      << report.problems.front();
}

TEST(CheckTest, ATruncatedFileIsReported) {
  TempDir dir;
  testing::write_file(dir / "a.mcap", testing::sample_messages(20));
  auto bytes = testing::read_bytes(dir / "a.mcap");
  bytes.resize(bytes.size() - 50);
  testing::write_bytes(dir / "a.mcap", bytes);
  const CheckReport report = check_file(dir / "a.mcap");
  ASSERT_FALSE(report.ok());
}

}  // namespace
}  // namespace apo::recorder
