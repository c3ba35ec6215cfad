// The recorder's config: defaults, every key, and errors naming the key.

#include "apo/recorder/params.hpp"

#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "fixtures.hpp"

namespace apo::recorder {
namespace {

TEST(RecorderParamsTest, EmptyConfigKeepsTheDefaults) {
  const RecorderParams p = recorder_params_from_json(nlohmann::json::object(), "r.json");
  EXPECT_EQ(p.output_directory, "recordings");
  EXPECT_EQ(p.compression, Compression::kZstd);
  EXPECT_TRUE(p.topics.empty());
  EXPECT_EQ(p.split_size_bytes, 0u);
}

TEST(RecorderParamsTest, EveryKeyIsRead) {
  const auto j = nlohmann::json::parse(R"({
    "output_directory": "/data/rec", "file_prefix": "lab", "topics": ["apo/world/model"],
    "compression": "lz4", "compression_level": 3, "chunk_size_bytes": 4096,
    "chunk_duration_s": 0.5, "split_size_bytes": 1000000, "split_duration_s": 60
  })");
  const RecorderParams p = recorder_params_from_json(j, "r.json");
  EXPECT_EQ(p.output_directory, "/data/rec");
  EXPECT_EQ(p.file_prefix, "lab");
  EXPECT_EQ(p.topics, std::vector<std::string>{"apo/world/model"});
  EXPECT_EQ(p.compression, Compression::kLz4);
  EXPECT_EQ(p.compression_level, 3);
  EXPECT_EQ(p.chunk_size_bytes, 4096u);
  EXPECT_DOUBLE_EQ(p.chunk_duration_s, 0.5);
  EXPECT_EQ(p.split_size_bytes, 1000000u);
  EXPECT_DOUBLE_EQ(p.split_duration_s, 60);
}

TEST(RecorderParamsTest, ErrorsNameTheKey) {
  const auto fails_with = [](const char* text, const char* key) {
    try {
      recorder_params_from_json(nlohmann::json::parse(text), "r.json");
      ADD_FAILURE() << text << " was accepted";
    } catch (const ParamError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("r.json"), std::string::npos) << e.what();
    }
  };
  fails_with(R"({"compression": "gzip"})", "compression");
  fails_with(R"({"chunk_size_bytes": 10})", "chunk_size_bytes");
  fails_with(R"({"chunk_duration_s": 0})", "chunk_duration_s");
  fails_with(R"({"topics": "apo/status"})", "topics");
  fails_with(R"({"file_prefix": "a/b"})", "file_prefix");
  fails_with(R"({"outputdir": "x"})", "outputdir");
}

TEST(RecorderParamsTest, RelativeDirectoriesFollowTheStateDirectory) {
  EXPECT_EQ(resolve_output_directory("rec", "/var/lib/apo"), "/var/lib/apo/rec");
  EXPECT_EQ(resolve_output_directory("rec", "/var/lib/apo:/var/lib/other"), "/var/lib/apo/rec");
  EXPECT_EQ(resolve_output_directory("/abs", "/var/lib/apo"), "/abs");
  EXPECT_EQ(resolve_output_directory("rec", ""), std::filesystem::current_path() / "rec");
}

TEST(RecorderParamsTest, RecordingNamesAreUtcStampsAndNeverReused) {
  testing::TempDir dir;
  // 2023-11-14 22:13:20 UTC.
  const std::uint64_t t = 1'700'000'000'000'000'000ULL;
  const auto first = recording_path(dir.path(), "apo", t);
  EXPECT_EQ(first, dir / "apo-20231114-221320.mcap");
  testing::write_bytes(first, {1});
  EXPECT_EQ(recording_path(dir.path(), "apo", t), dir / "apo-20231114-221320-1.mcap");
  EXPECT_EQ(split_path("/x/rec.mcap", 2), "/x/rec_2.mcap");
}

}  // namespace
}  // namespace apo::recorder
