#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <vector>

#include <gtest/gtest.h>

#include "apo/common/state_file.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "conversions.hpp"
#include "frames.hpp"
#include "segmenter_node.hpp"

namespace apo::segmenter {
namespace {

using namespace std::chrono_literals;

int test_domain() { return 1 + static_cast<int>(getpid() % 200); }

// The node on its own participant, and a second participant for the test's camera and
// listeners, as if they were other processes. The two participants are shared by the suite's
// tests: the loopback profile's initial peers reach only the first few participants of a process.
class SegmenterNodeTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    node_participant = std::make_unique<dds::Participant>(
        "segmenter", dds::DdsOptions{.domain_id = test_domain()});
    test_participant = std::make_unique<dds::Participant>(
        "segmenter-test", dds::DdsOptions{.domain_id = test_domain()});
  }
  static void TearDownTestSuite() {
    test_participant.reset();
    node_participant.reset();
  }

  SegmenterNodeTest()
      : loop_(&node_participant->health()),
        context_(info_, *node_participant, loop_, nlohmann::json::object(), "test"),
        node_(context_),
        images_(*test_participant, dds::kCameraImage),
        events_(*test_participant, dds::kSegmentEvent),
        captures_(*test_participant, dds::kCaptureRequest),
        dropped_before_(node_participant->health().snapshot().dropped_invalid) {
    loop_.on(events_, [this](msg::SegmentEvent& m) { received_.push_back(from_msg(m)); });
    loop_.on(captures_, [this](msg::CaptureRequest& m) { requests_.push_back(m); });
    EXPECT_TRUE(images_.wait_for_readers(1, 10s));
    EXPECT_TRUE(loop_.run_until([&] { return events_.matched_writers() >= 1; }, 10s));
    EXPECT_TRUE(loop_.run_until([&] { return captures_.matched_writers() >= 1; }, 10s));
  }

  std::uint64_t dropped() const {
    return node_participant->health().snapshot().dropped_invalid - dropped_before_;
  }

  // Publishes frame k and waits until the node has looked at it.
  void send(std::uint64_t k, const cv::Mat& image) {
    msg::Image m;
    msg::Header h;
    h.stamp_ns(k * 1'000'000'000ULL / 30);
    h.sequence_number(k + 1);
    h.frame_id("camera");
    m.header(h);
    m.frame_index(k);
    m.width(static_cast<std::uint32_t>(image.cols));
    m.height(static_cast<std::uint32_t>(image.rows));
    m.step(static_cast<std::uint32_t>(image.cols));
    m.encoding(msg::PIXEL_MONO8);
    m.data().assign(image.data, image.data + image.total());
    send(m);
  }
  void send(const msg::Image& m) {
    const auto seen = [&] {
      const auto h = node_participant->health().snapshot();
      return h.received + h.dropped_invalid;
    };
    const std::uint64_t before = seen();
    images_.write(m);
    EXPECT_TRUE(loop_.run_until([&] { return seen() > before; }, 10s)) << m.frame_index();
  }

  static inline std::unique_ptr<dds::Participant> node_participant;
  static inline std::unique_ptr<dds::Participant> test_participant;
  dds::ServiceInfo info_{.name = "segmenter", .implementation = "", .summary = "test"};
  dds::Loop loop_;
  dds::ServiceContext context_;
  SegmenterNode node_;
  dds::Writer<msg::Image> images_;
  dds::Reader<msg::SegmentEvent> events_;
  dds::Reader<msg::CaptureRequest> captures_;
  std::vector<SegmentEvent> received_;
  std::vector<msg::CaptureRequest> requests_;
  std::uint64_t dropped_before_ = 0;
};

// Quiet, a hand for frames 30..59, quiet: the initial capture, the task's three events and its
// post capture, over DDS.
TEST_F(SegmenterNodeTest, PublishesEventsAndCaptureRequests) {
  std::uint64_t k = 0;
  for (; k < 30; ++k) {
    send(k, testing::synthetic_frame(k));
  }
  for (; k < 60; ++k) {
    send(k,
         testing::synthetic_frame(k, 1.0, testing::Square{.x = static_cast<int>(8 * k), .y = 100}));
  }
  for (; k < 100; ++k) {
    send(k, testing::synthetic_frame(k));
  }
  ASSERT_TRUE(loop_.run_until([&] { return requests_.size() >= 2; }, 10s));
  EXPECT_EQ(requests_[0].purpose(), msg::CAPTURE_INITIAL);
  EXPECT_EQ(requests_[0].capture_id(), 1U);
  EXPECT_EQ(requests_[1].purpose(), msg::CAPTURE_POST_SEGMENT);
  EXPECT_EQ(requests_[1].header().segment_id(), 1U);
  EXPECT_EQ(requests_[1].capture_id(), 2U);
  ASSERT_TRUE(loop_.run_until(
      [&] { return !received_.empty() && received_.back().kind == EventKind::kSceneStable; }, 10s));
  const SegmentEvent& stable = received_.back();
  EXPECT_EQ(stable.segment_id, 1U);
  EXPECT_EQ(stable.first_frame, 30U);
  EXPECT_EQ(stable.last_frame, 59U);
  EXPECT_EQ(stable.start_stamp_ns, 30 * 1'000'000'000ULL / 30);
  EXPECT_EQ(received_.front().kind, EventKind::kTaskStarted);
  EXPECT_EQ(node_.segmenter().segments(), 1U);
}

// A frame whose data disagrees with step * height is dropped and counted by the reader, a frame
// too small to measure by the node; frames after them are still segmented.
TEST_F(SegmenterNodeTest, BadFramesAreDroppedAndCounted) {
  send(0, testing::synthetic_frame(0));
  msg::Image bad;
  bad.frame_index(1);
  bad.width(640);
  bad.height(480);
  bad.step(640);
  bad.encoding(msg::PIXEL_MONO8);
  bad.data().resize(1000);
  send(bad);
  EXPECT_EQ(dropped(), 1U);
  send(2, cv::Mat(4, 4, CV_8UC1, cv::Scalar(0)));
  EXPECT_EQ(dropped(), 2U);
  EXPECT_EQ(node_.segmenter().frames_processed(), 1U);
  for (std::uint64_t k = 3; k < 30; ++k) {
    send(k, testing::synthetic_frame(k));
  }
  EXPECT_EQ(node_.segmenter().frames_processed(), 28U);
  ASSERT_TRUE(loop_.run_until([&] { return !requests_.empty(); }, 10s));
  EXPECT_EQ(requests_[0].purpose(), msg::CAPTURE_INITIAL);
}

// A restarted node goes on from its state file; a corrupt one is reported and ignored.
TEST_F(SegmenterNodeTest, RestoresItsStateAndIgnoresACorruptFile) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() /
                                    ("apo-segmenter-state-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  ::setenv("STATE_DIRECTORY", dir.c_str(), 1);
  SegmenterState state;
  state.segments = 2;
  state.initial_requested = true;
  state.any_task = true;
  StateFile(dir / "segmenter.state")
      .save({{"format", "apo-segmenter/1"},
             {"segmenter", state_to_json(state)},
             {"pending_captures", nlohmann::json::array()},
             {"capture_sequence", 3},
             {"event_sequence", 6}});
  {
    SegmenterNode restarted(context_);
    EXPECT_EQ(restarted.segmenter().segments(), 2U);
    EXPECT_FALSE(restarted.segmenter().task_active());
  }
  std::ofstream(dir / "segmenter.state") << "APOSTATE 1 10 0 0000000000000000\n{\"trunc";
  {
    SegmenterNode fresh(context_);
    EXPECT_EQ(fresh.segmenter().segments(), 0U);
    const std::string error = node_participant->health().snapshot().last_error;
    EXPECT_NE(error.find("segmenter.state ignored"), std::string::npos) << error;
  }
  ::unsetenv("STATE_DIRECTORY");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace apo::segmenter
