// McapWriter and McapReader together: messages come back complete and in log-time order, by
// topic and time range, with every compression and chunk size; the summary matches; reindex of
// a complete file changes nothing.

#include <algorithm>

#include <gtest/gtest.h>

#include "apo/recorder/check.hpp"
#include "apo/recorder/info.hpp"
#include "apo/recorder/reader.hpp"
#include "apo/recorder/reindex.hpp"
#include "fixtures.hpp"

namespace apo::recorder {
namespace {

using testing::TempDir;
using testing::TestMessage;

std::vector<TestMessage> read_all(const McapReader& reader, const ReadOptions& options = {}) {
  std::vector<TestMessage> out;
  reader.read_messages(options, [&](const MessageView& m) {
    out.push_back({m.channel.topic, m.header.log_time, m.header.publish_time, m.header.sequence,
                   std::vector<std::uint8_t>(m.data.begin(), m.data.end())});
    return true;
  });
  return out;
}

// The messages in the order a reader must return them: by log time, ties in write order.
std::vector<TestMessage> by_time(std::vector<TestMessage> v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  return v;
}

void expect_same(const std::vector<TestMessage>& got, const std::vector<TestMessage>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].topic, want[i].topic) << i;
    EXPECT_EQ(got[i].log_time, want[i].log_time) << i;
    EXPECT_EQ(got[i].publish_time, want[i].publish_time) << i;
    EXPECT_EQ(got[i].sequence, want[i].sequence) << i;
    EXPECT_EQ(got[i].data, want[i].data) << i;
  }
}

struct Case {
  Compression compression;
  std::uint64_t chunk_size;
};

class ReaderWriterTest : public ::testing::TestWithParam<Case> {};

TEST_P(ReaderWriterTest, MessagesComeBackInLogTimeOrder) {
  TempDir dir;
  const auto messages = testing::sample_messages(500);
  WriterOptions options;
  options.compression = GetParam().compression;
  options.chunk_size = GetParam().chunk_size;
  testing::write_file(dir / "a.mcap", messages, options);

  const McapReader reader(dir / "a.mcap");
  const FileSummary& s = reader.summary();
  EXPECT_TRUE(s.from_summary);
  EXPECT_FALSE(s.truncated);
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_EQ(s.statistics.message_count, messages.size());
  EXPECT_EQ(s.channels.size(), 3u);
  EXPECT_EQ(s.schemas.size(), 3u);
  EXPECT_EQ(s.statistics.chunk_count, s.chunk_indexes.size());
  expect_same(read_all(reader), by_time(messages));
  EXPECT_TRUE(check_file(dir / "a.mcap").ok());
}

TEST_P(ReaderWriterTest, TopicAndTimeSelection) {
  TempDir dir;
  const auto messages = testing::sample_messages(300);
  WriterOptions options;
  options.compression = GetParam().compression;
  options.chunk_size = GetParam().chunk_size;
  testing::write_file(dir / "a.mcap", messages, options);
  const McapReader reader(dir / "a.mcap");

  ReadOptions only_b;
  only_b.topics = std::set<std::string>{"/b"};
  std::vector<TestMessage> want;
  std::copy_if(messages.begin(), messages.end(), std::back_inserter(want),
               [](const auto& m) { return m.topic == "/b"; });
  expect_same(read_all(reader, only_b), by_time(want));

  ReadOptions window;
  window.start_time = messages[100].log_time;
  window.end_time = messages[200].log_time;
  want.clear();
  std::copy_if(messages.begin(), messages.end(), std::back_inserter(want), [&](const auto& m) {
    return m.log_time >= window.start_time && m.log_time <= window.end_time;
  });
  expect_same(read_all(reader, window), by_time(want));

  ReadOptions none;
  none.topics = std::set<std::string>{"/nothing"};
  EXPECT_TRUE(read_all(reader, none).empty());

  // Stopping early.
  int seen = 0;
  reader.read_messages({}, [&](const MessageView&) { return ++seen < 5; });
  EXPECT_EQ(seen, 5);
}

INSTANTIATE_TEST_SUITE_P(Options, ReaderWriterTest,
                         ::testing::Values(Case{Compression::kNone, 1 << 20},
                                           Case{Compression::kZstd, 1 << 20},
                                           Case{Compression::kLz4, 1 << 20},
                                           Case{Compression::kZstd, 4096},
                                           Case{Compression::kNone, 1024}),
                         [](const auto& info) {
                           const auto name = to_string(info.param.compression);
                           return (name.empty() ? std::string("none") : std::string(name)) +
                                  "_chunk" + std::to_string(info.param.chunk_size);
                         });

TEST(ReaderWriterTest, MessageLargerThanAChunk) {
  TempDir dir;
  std::vector<TestMessage> messages(3);
  for (std::size_t i = 0; i < messages.size(); ++i) {
    messages[i] = {"/img", 1000 + i, 999 + i, static_cast<std::uint32_t>(i),
                   std::vector<std::uint8_t>(300000 + i, static_cast<std::uint8_t>(i))};
  }
  WriterOptions options;
  options.chunk_size = 4096;
  testing::write_file(dir / "big.mcap", messages, options);
  const McapReader reader(dir / "big.mcap");
  EXPECT_EQ(reader.summary().chunk_indexes.size(), 3u);
  expect_same(read_all(reader), messages);
}

TEST(ReaderWriterTest, ChannelMetadataAndSchemasRoundTrip) {
  TempDir dir;
  {
    McapWriter w(dir / "m.mcap");
    const auto schema = w.add_schema("apo::msg::Image", "omgidl", "module apo { };");
    w.add_channel(schema, "apo/camera/image", "cdr",
                  {{"reliability", "best_effort"}, {"qos_preset", "sensor_data"}});
    w.write_metadata({"recording", {{"host", "h"}, {"user", "u"}}});
    w.close();
  }
  const McapReader reader(dir / "m.mcap");
  const FileSummary& s = reader.summary();
  const Channel* c = s.channel("apo/camera/image");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->message_encoding, "cdr");
  EXPECT_EQ(c->metadata.at("qos_preset"), "sensor_data");
  ASSERT_NE(s.schema_of(*c), nullptr);
  EXPECT_EQ(s.schema_of(*c)->name, "apo::msg::Image");
  EXPECT_EQ(s.schema_of(*c)->encoding, "omgidl");
  ASSERT_EQ(s.metadata_indexes.size(), 1u);
  const Metadata m = reader.read_metadata(s.metadata_indexes[0]);
  EXPECT_EQ(m.name, "recording");
  EXPECT_EQ(m.metadata.at("user"), "u");
  EXPECT_EQ(s.statistics.message_count, 0u);
  EXPECT_TRUE(check_file(dir / "m.mcap").ok());
}

TEST(ReaderWriterTest, ReindexOfACompleteFileChangesNothing) {
  TempDir dir;
  WriterOptions options;
  options.chunk_size = 8192;
  testing::write_file(dir / "a.mcap", testing::sample_messages(200), options);
  const auto before = testing::read_bytes(dir / "a.mcap");
  const ReindexReport report = reindex(dir / "a.mcap");
  EXPECT_FALSE(report.was_truncated);
  EXPECT_TRUE(report.problems.empty());
  EXPECT_EQ(report.messages, 200u);
  EXPECT_EQ(testing::read_bytes(dir / "a.mcap"), before);
}

TEST(ReaderWriterTest, InfoListsTopicsCountsAndCompression) {
  TempDir dir;
  WriterOptions options;
  options.chunk_size = 8192;
  testing::write_file(dir / "a.mcap", testing::sample_messages(100), options);
  const McapReader reader(dir / "a.mcap");
  const auto j = info_json(reader.summary());
  EXPECT_EQ(j["messages"], 100);
  EXPECT_EQ(j["channels"].size(), 3u);
  EXPECT_EQ(j["channels"][0]["topic"], "/a");
  EXPECT_EQ(j["channels"][0]["messages"], 60);
  EXPECT_TRUE(j["compression"].contains("zstd"));
  EXPECT_FALSE(j["truncated"].get<bool>());
  const std::string text = format_info(reader.summary());
  EXPECT_NE(text.find("/b"), std::string::npos);
  EXPECT_NE(text.find("messages:     100"), std::string::npos) << text;
  EXPECT_NE(text.find("zstd"), std::string::npos);
}

TEST(ReaderWriterTest, WriterRefusesUnknownChannelsAndWritesAfterClose) {
  TempDir dir;
  McapWriter w(dir / "a.mcap");
  const std::vector<std::uint8_t> data = {0, 1, 0, 0};
  EXPECT_THROW(w.write({9, 0, 1, 1}, data), McapError);
  EXPECT_THROW(w.add_channel(5, "/t", "cdr", {}), McapError);
  w.close();
  EXPECT_THROW(w.add_schema("s", "omgidl", ""), McapError);
  EXPECT_THROW(McapWriter(dir / "no" / "such" / "dir.mcap"), McapError);
}

}  // namespace
}  // namespace apo::recorder
