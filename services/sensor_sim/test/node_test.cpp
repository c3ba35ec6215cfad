#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "conversions.hpp"
#include "sensor_sim_node.hpp"
#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

using namespace std::chrono_literals;

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

std::filesystem::path truth_file() {
  return std::filesystem::temp_directory_path() /
         ("apo-sensor-sim-node-test-" + std::to_string(getpid()) + ".json");
}

nlohmann::json config() {
  return {{"scenario", testing::scenario_file("paper").string()},
          {"time_scale", 10.0},
          {"ground_truth_file", truth_file().string()}};
}

// The node on its own participant, and a second participant for the test's segmenter stand-in,
// as if they were other processes. The two participants are shared by the suite's tests: the
// loopback profile's initial peers reach only the first few participants of a process.
class SensorSimNodeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    node_participant = std::make_unique<dds::Participant>(
        "sensor-sim", dds::DdsOptions{.domain_id = test_domain()});
    test_participant = std::make_unique<dds::Participant>(
        "sensor-sim-test", dds::DdsOptions{.domain_id = test_domain()});
  }
  static void TearDownTestSuite() {
    test_participant.reset();
    node_participant.reset();
  }

  SensorSimNodeTest()
      : loop_(&node_participant->health()),
        context_(info_, *node_participant, loop_, config(), "test"),
        node_(context_),
        images_(*test_participant, dds::kCameraImage),
        ranges_(*test_participant, dds::kCameraRange),
        requests_(*test_participant, dds::kCaptureRequest),
        dropped_before_(node_participant->health().snapshot().dropped_invalid) {
    loop_.on(images_, [this](msg::Image& m) {
      frames_.push_back(m.frame_index());
      stamps_.push_back(m.header().stamp_ns());
      sizes_.push_back(m.data().size());
    });
    loop_.on(ranges_, [this](msg::RangeImage& m) { range_images_.push_back(m); });
    EXPECT_TRUE(requests_.wait_for_readers(1, 10s));
  }
  ~SensorSimNodeTest() override { std::filesystem::remove(truth_file()); }
  SensorSimNodeTest(const SensorSimNodeTest&) = delete;
  SensorSimNodeTest& operator=(const SensorSimNodeTest&) = delete;
  SensorSimNodeTest(SensorSimNodeTest&&) = delete;
  SensorSimNodeTest& operator=(SensorSimNodeTest&&) = delete;

  msg::CaptureRequest request(std::uint64_t id, msg::CapturePurpose purpose,
                              std::uint64_t segment) {
    msg::CaptureRequest m;
    msg::Header h;
    h.sequence_number(id);
    h.segment_id(segment);
    m.header(h);
    m.capture_id(id);
    m.purpose(purpose);
    return m;
  }

  static inline std::unique_ptr<dds::Participant> node_participant;
  static inline std::unique_ptr<dds::Participant> test_participant;
  dds::ServiceInfo info_{.name = "sensor-sim", .implementation = "", .summary = "test"};
  dds::Loop loop_;
  dds::ServiceContext context_;
  SensorSimNode node_;
  dds::Reader<msg::Image> images_;
  dds::Reader<msg::RangeImage> ranges_;
  dds::Writer<msg::CaptureRequest> requests_;
  std::vector<std::uint64_t> frames_;
  std::vector<std::uint64_t> stamps_;
  std::vector<std::size_t> sizes_;
  std::vector<msg::RangeImage> range_images_;
  std::uint64_t dropped_before_ = 0;
};

// Frames come in order, 640 x 480, stamped 1/30 s apart in simulated time.
TEST_F(SensorSimNodeTest, PublishesFrames) {
  ASSERT_TRUE(loop_.run_until([&] { return frames_.size() >= 20; }, 20s));
  for (std::size_t i = 1; i < frames_.size(); ++i) {
    EXPECT_GT(frames_[i], frames_[i - 1]);
    EXPECT_NEAR(static_cast<double>(stamps_[i] - stamps_[i - 1]),
                static_cast<double>(frames_[i] - frames_[i - 1]) * 1e9 / 30.0, 2.0);
    EXPECT_EQ(sizes_[i], 640U * 480U);
  }
}

// A capture request is answered with a range image of the same id, segment and purpose.
TEST_F(SensorSimNodeTest, AnswersCaptureRequests) {
  ASSERT_TRUE(loop_.run_until([&] { return ranges_.matched_writers() >= 1; }, 10s));
  requests_.write(request(7, msg::CAPTURE_INITIAL, 0));
  requests_.write(request(8, msg::CAPTURE_POST_SEGMENT, 2));
  ASSERT_TRUE(loop_.run_until([&] { return range_images_.size() >= 2; }, 20s));
  const msg::RangeImage& initial = range_images_[0];
  EXPECT_EQ(initial.capture_id(), 7U);
  EXPECT_EQ(initial.purpose(), msg::CAPTURE_INITIAL);
  EXPECT_EQ(initial.header().segment_id(), 0U);
  EXPECT_EQ(initial.header().frame_id(), "sensor");
  EXPECT_EQ(initial.intrinsics().width(), 640U);
  EXPECT_EQ(initial.depth_m().size(), 640U * 480U);
  const RangeImageData image = from_msg(initial);
  EXPECT_NEAR(image.depth(100, 100), 0.8, 0.01);  // the work table, empty at the start
  EXPECT_EQ(range_images_[1].capture_id(), 8U);
  EXPECT_EQ(range_images_[1].header().segment_id(), 2U);
  EXPECT_EQ(range_images_[1].purpose(), msg::CAPTURE_POST_SEGMENT);
}

// An invalid request (a post capture without a segment) is dropped and counted; the node still
// answers the next one.
TEST_F(SensorSimNodeTest, InvalidRequestsAreDroppedAndCounted) {
  ASSERT_TRUE(loop_.run_until([&] { return ranges_.matched_writers() >= 1; }, 10s));
  requests_.write(request(1, msg::CAPTURE_POST_SEGMENT, 0));
  ASSERT_TRUE(loop_.run_until(
      [&] { return node_participant->health().snapshot().dropped_invalid > dropped_before_; },
      10s));
  requests_.write(request(2, msg::CAPTURE_POST_SEGMENT, 1));
  ASSERT_TRUE(loop_.run_until([&] { return !range_images_.empty(); }, 20s));
  EXPECT_EQ(range_images_[0].capture_id(), 2U);
}

// The ground truth is written at start-up, never published.
TEST_F(SensorSimNodeTest, WritesTheGroundTruthFile) {
  const nlohmann::json truth = load_json_file(truth_file());
  EXPECT_EQ(truth["scenario"], "paper");
  EXPECT_EQ(truth["tasks"].size(), 3U);
}

TEST(SensorSimNodeConfigTest, RejectsBadConfig) {
  dds::Participant participant("sensor-sim-bad", {.domain_id = test_domain()});
  dds::Loop loop(&participant.health());
  const dds::ServiceInfo info{.name = "sensor-sim", .implementation = "", .summary = "test"};
  dds::ServiceContext ctx(info, participant, loop, {{"frame_rate", 30}}, "bad.json");
  EXPECT_THAT(
      [&] { SensorSimNode node(ctx); },
      ::testing::ThrowsMessage<ParamError>(::testing::HasSubstr("unknown key \"frame_rate\"")));
  dds::ServiceContext missing(info, participant, loop, {{"scenario", "/nonexistent.json"}},
                              "x.json");
  EXPECT_THROW(SensorSimNode node(missing), ParamError);
}

}  // namespace
}  // namespace apo::sensor_sim
