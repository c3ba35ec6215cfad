// Across processes: every message type travels between two processes with its topic's QoS; a late
// joiner gets transient-local state; a killed writer is reported dead by liveliness within 2 s;
// `apo topic echo` prints what `apo topic pub` published; invalid samples are dropped and counted.

#include "apo/dds/topics.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "process.hpp"

namespace apo {
namespace {

using namespace std::chrono_literals;
using testing::Process;

std::string apo_cli() { return testing::bin_dir() + "/apo"; }

std::map<std::string, std::string> domain_env() {
  return {{"APO_DOMAIN_ID", std::to_string(testing::test_domain())}};
}

// Writes j to a temporary file and returns "@path" for `apo topic pub`.
class JsonFile {
 public:
  explicit JsonFile(const nlohmann::json& j)
      : path_("/tmp/apo-topics-test-" + std::to_string(getpid()) + "-" +
              std::to_string(counter_++) + ".json") {
    std::ofstream(path_) << j.dump();
  }
  ~JsonFile() { std::remove(path_.c_str()); }
  JsonFile(const JsonFile&) = delete;
  JsonFile& operator=(const JsonFile&) = delete;
  std::string arg() const { return "@" + path_; }

 private:
  static inline int counter_ = 0;
  std::string path_;
};

template <class T>
class TopicExchangeTest : public ::testing::Test {};

template <class T>
struct TopicOf;
template <>
struct TopicOf<msg::Image> {
  static constexpr auto kTopic = dds::kCameraImage;
};
template <>
struct TopicOf<msg::CaptureRequest> {
  static constexpr auto kTopic = dds::kCaptureRequest;
};
template <>
struct TopicOf<msg::RangeImage> {
  static constexpr auto kTopic = dds::kCameraRange;
};
template <>
struct TopicOf<msg::SegmentEvent> {
  static constexpr auto kTopic = dds::kSegmentEvent;
};
template <>
struct TopicOf<msg::WorldModel> {
  static constexpr auto kTopic = dds::kWorldModel;
};
template <>
struct TopicOf<msg::RelationTransition> {
  static constexpr auto kTopic = dds::kRelationTransition;
};
template <>
struct TopicOf<msg::TaskPlan> {
  static constexpr auto kTopic = dds::kTaskPlan;
};
template <>
struct TopicOf<msg::ExecutionResult> {
  static constexpr auto kTopic = dds::kExecutionResult;
};
template <>
struct TopicOf<msg::ServiceStatus> {
  static constexpr auto kTopic = dds::kStatus;
};

using MessageTypes = ::testing::Types<msg::Image, msg::CaptureRequest, msg::RangeImage,
                                      msg::SegmentEvent, msg::WorldModel, msg::RelationTransition,
                                      msg::TaskPlan, msg::ExecutionResult, msg::ServiceStatus>;
TYPED_TEST_SUITE(TopicExchangeTest, MessageTypes);

// One process publishes the reference sample, another echoes it: the decoded echo equals the
// sample, and a third party's discovery sees the writer with the topic's QoS preset.
TYPED_TEST(TopicExchangeTest, SampleCrossesProcessesWithItsQos) {
  const auto topic = TopicOf<TypeParam>::kTopic;
  const TypeParam sample = msg::testing::sample<TypeParam>();
  const JsonFile file(msg::to_json(sample));
  Process echo({apo_cli(), "topic", "echo", std::string(topic.name), "--full", "--count", "1",
                "--timeout", "30"},
               domain_env());
  Process pub({apo_cli(), "topic", "pub", std::string(topic.name), file.arg(), "--rate", "5"},
              domain_env());
  const auto line = echo.read_line(30s);
  ASSERT_TRUE(line.has_value()) << "no sample echoed; echo stderr: " << echo.stderr_text()
                                << "\npub stderr: " << pub.stderr_text();
  // Compared as JSON: NaN depths (no return) never compare equal as floats.
  EXPECT_EQ(msg::to_json(msg::from_json<TypeParam>(nlohmann::json::parse(*line))),
            msg::to_json(sample));
  EXPECT_EQ(echo.wait(10s), 0);

  Process list({apo_cli(), "topic", "list", "--json", "--wait", "2"}, domain_env());
  bool seen = false;
  while (const auto l = list.read_line(15s)) {
    const auto j = nlohmann::json::parse(*l);
    if (j["topic"] == topic.name) {
      seen = true;
      EXPECT_EQ(j["type"], msg::MessageTraits<TypeParam>::kName);
      EXPECT_EQ(j["writers"], 1);
      EXPECT_EQ(j["qos"], std::string(dds::to_string(topic.qos)));
    }
  }
  EXPECT_TRUE(seen) << "topic list did not show " << topic.name;
}

TEST(TopicTest, LateJoinerReceivesTransientLocalState) {
  const JsonFile file(msg::to_json(msg::testing::sample<msg::WorldModel>()));
  Process pub({apo_cli(), "topic", "pub", "apo/world/model", file.arg(), "--count", "1"},
              domain_env());
  ASSERT_TRUE(pub.wait_for_stderr("published 1", 20s)) << pub.stderr_text();
  // The reader is created only now, after the sample was written and the writer went idle.
  Process echo({apo_cli(), "topic", "echo", "apo/world/model", "--count", "1", "--timeout", "20"},
               domain_env());
  const auto line = echo.read_line(25s);
  ASSERT_TRUE(line.has_value()) << echo.stderr_text();
  EXPECT_EQ(nlohmann::json::parse(*line)["manipulated_instance_id"], "block-1");
}

// Fast DDS announces a participant to the initial peers' ports of participant ids 0 to
// maxInitialPeersRange - 1 only; with the default range of 4, two participants that both got
// higher ids (the fifth and later process on a host) never discover each other. The whole
// pipeline is seven processes, so the profile widens the range; this checks the fifth writer and
// the sixth participant still meet.
TEST(TopicTest, ParticipantsBeyondTheFourthDiscoverEachOther) {
  constexpr int kWriters = 5;
  std::vector<std::unique_ptr<JsonFile>> files;
  std::vector<std::unique_ptr<Process>> writers;
  for (int k = 1; k <= kWriters; ++k) {
    nlohmann::json j = msg::to_json(msg::testing::sample<msg::WorldModel>());
    j["segment_id"] = k;
    j["header"]["segment_id"] = k;
    files.push_back(std::make_unique<JsonFile>(j));
    writers.push_back(std::make_unique<Process>(
        std::vector<std::string>{apo_cli(), "topic", "pub", "apo/world/model", files.back()->arg(),
                                 "--count", "1"},
        domain_env()));
    // One at a time, so the writers hold participant ids 0 to 4 in order.
    ASSERT_TRUE(writers.back()->wait_for_stderr("published 1", 20s))
        << writers.back()->stderr_text();
  }
  Process echo({apo_cli(), "topic", "echo", "apo/world/model", "--count",
                std::to_string(kWriters), "--timeout", "20"},
               domain_env());
  std::set<int> segments;
  for (int i = 0; i < kWriters; ++i) {
    const auto line = echo.read_line(25s);
    ASSERT_TRUE(line.has_value()) << "segments received: " << segments.size() << "\n"
                                  << echo.stderr_text();
    segments.insert(nlohmann::json::parse(*line)["segment_id"].get<int>());
  }
  EXPECT_EQ(segments.size(), static_cast<std::size_t>(kWriters));
}

TEST(TopicTest, KilledWriterIsReportedDeadWithinTwoSeconds) {
  const JsonFile file(msg::to_json(msg::testing::sample<msg::ServiceStatus>()));
  Process watch({apo_cli(), "status", "--watch", "--json"}, domain_env());
  Process pub({apo_cli(), "topic", "pub", "apo/status", file.arg(), "--count", "1"}, domain_env());
  const auto appeared = watch.wait_for_line(
      [](const std::string& l) { return l.find("\"appeared\"") != std::string::npos; }, 30s);
  ASSERT_TRUE(appeared.has_value()) << watch.stderr_text();
  const auto killed_at = std::chrono::steady_clock::now();
  pub.signal(SIGKILL);
  const auto dead = watch.wait_for_line(
      [](const std::string& l) { return l.find("\"dead\"") != std::string::npos; }, 10s);
  ASSERT_TRUE(dead.has_value()) << "no liveliness loss reported";
  EXPECT_LT(std::chrono::steady_clock::now() - killed_at, 2s);
  EXPECT_EQ(nlohmann::json::parse(*dead)["service"], "planner");
  EXPECT_EQ(nlohmann::json::parse(*dead)["alive"], false);
}

TEST(TopicTest, EchoOfUnknownTopicSaysSo) {
  Process echo({apo_cli(), "topic", "echo", "apo/nonsense"}, domain_env());
  EXPECT_EQ(echo.wait(20s), 2);
  EXPECT_NE(echo.stderr_text().find("unknown topic 'apo/nonsense'"), std::string::npos);
}

TEST(TopicTest, PubOfMalformedSampleNamesTheField) {
  Process pub({apo_cli(), "topic", "pub", "apo/world/model", R"({"objects": [{"X_WO": 3}]})"},
              domain_env());
  EXPECT_EQ(pub.wait(20s), 2);
  EXPECT_NE(pub.stderr_text().find("objects[0].X_WO: expected object, got number"),
            std::string::npos)
      << pub.stderr_text();
}

}  // namespace
}  // namespace apo
