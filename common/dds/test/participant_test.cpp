#include "apo/dds/participant.hpp"

#include <chrono>
#include <cstdlib>
#include <set>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "apo/dds/qos.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/writer.hpp"
#include "apo/msg/testing/samples.hpp"
#include "test_domain.hpp"

namespace apo::dds {
namespace {

using namespace std::chrono_literals;
using msg::testing::sample;

TEST(ParticipantTest, DefaultProfileUsesOnlyUserTransports) {
  Participant p("participant_test", DdsOptions{.domain_id = testing::test_domain()});
  eprosima::fastdds::dds::DomainParticipantQos qos;
  p.get().get_qos(qos);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  EXPECT_EQ(qos.transport().user_transports.size(), 2u);  // shared memory + UDPv4 on 127.0.0.1
  EXPECT_EQ(qos.name().to_string(), "participant_test");
}

TEST(ParticipantTest, ParseDomainIdRejectsGarbage) {
  EXPECT_EQ(parse_domain_id("17", "--domain"), 17);
  EXPECT_THROW(parse_domain_id("17x", "--domain"), std::invalid_argument);
  EXPECT_THROW(parse_domain_id("-1", "--domain"), std::invalid_argument);
  EXPECT_THROW(parse_domain_id("233", "--domain"), std::invalid_argument);
  EXPECT_THROW(parse_domain_id("", "--domain"), std::invalid_argument);
}

TEST(ParticipantTest, SameTopicNameWithAnotherTypeIsAnError) {
  Participant p("participant_test", DdsOptions{.domain_id = testing::test_domain()});
  Writer<msg::WorldModel> w(p, kWorldModel);
  const Topic<msg::TaskPlan> clash{kWorldModel.name, QosPreset::kState};
  EXPECT_THROW(Writer<msg::TaskPlan>(p, clash), std::runtime_error);
}

TEST(WriterReaderTest, ValidSampleArrivesAndIsCounted) {
  Participant p("participant_test", DdsOptions{.domain_id = testing::test_domain()});
  Writer<msg::WorldModel> w(p, kWorldModel);
  Reader<msg::WorldModel> r(p, kWorldModel);
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  w.write(sample<msg::WorldModel>());
  std::optional<msg::WorldModel> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    got = r.take();
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_TRUE(*got == sample<msg::WorldModel>());
  EXPECT_EQ(p.health().snapshot().received, 1u);
  EXPECT_EQ(p.health().snapshot().published, 1u);
}

TEST(WriterReaderTest, ReaderDropsAndCountsInvalidSample) {
  Participant p("participant_test", DdsOptions{.domain_id = testing::test_domain()});
  Writer<msg::WorldModel> w(p, kWorldModel);
  Reader<msg::WorldModel> r(p, kWorldModel);
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  msg::WorldModel bad = sample<msg::WorldModel>();
  bad.segment_id(3);  // disagrees with header.segment_id
  w.write(bad);       // writers do not validate; the reader must catch it
  msg::WorldModel good = sample<msg::WorldModel>();
  good.segment_id(4);
  good.header().segment_id(4);
  w.write(good);
  std::optional<msg::WorldModel> got;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!got && std::chrono::steady_clock::now() < deadline) {
    got = r.take();
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->segment_id(), 4u);
  const Health::Snapshot s = p.health().snapshot();
  EXPECT_EQ(s.dropped_invalid, 1u);
  EXPECT_NE(s.last_error.find("segment_id 3 differs from header.segment_id 2"), std::string::npos);
}

// Histories of many instances (one per segment or process) size each payload to its sample, not to
// the type's bound (3 MB for an ExecutionResult): tests/supervision/soak saw the executor grow by
// that per task. The few-sample presets keep Fast DDS's preallocated payloads.
TEST(QosTest, KeyedHistoriesSizePayloadsToTheirSamples) {
  namespace rtps = eprosima::fastrtps::rtps;
  for (const QosPreset preset : {QosPreset::kState, QosPreset::kStatus}) {
    EXPECT_EQ(writer_qos(preset).endpoint().history_memory_policy,
              rtps::DYNAMIC_RESERVE_MEMORY_MODE)
        << to_string(preset);
    EXPECT_EQ(reader_qos(preset).endpoint().history_memory_policy,
              rtps::DYNAMIC_RESERVE_MEMORY_MODE)
        << to_string(preset);
  }
  for (const QosPreset preset :
       {QosPreset::kSensorData, QosPreset::kCapture, QosPreset::kCommand}) {
    EXPECT_EQ(writer_qos(preset).endpoint().history_memory_policy,
              rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE)
        << to_string(preset);
  }
}

// A keyed state topic delivers samples far smaller than their type's bound, one per instance,
// with the dynamic payloads.
TEST(QosTest, StateSamplesArriveWithDynamicPayloads) {
  Participant p("participant_test", DdsOptions{.domain_id = testing::test_domain()});
  Writer<msg::ExecutionResult> w(p, kExecutionResult);
  Reader<msg::ExecutionResult> r(p, kExecutionResult);
  ASSERT_TRUE(w.wait_for_readers(1, 5s));
  for (std::uint64_t segment = 1; segment <= 20; ++segment) {
    msg::ExecutionResult result = sample<msg::ExecutionResult>();
    result.segment_id(segment);
    result.header().segment_id(segment);
    w.write(result);
  }
  std::set<std::uint64_t> segments;
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (segments.size() < 20 && std::chrono::steady_clock::now() < deadline) {
    if (const std::optional<msg::ExecutionResult> got = r.take()) {
      EXPECT_EQ(got->steps().size(), sample<msg::ExecutionResult>().steps().size());
      segments.insert(got->segment_id());
    } else {
      std::this_thread::sleep_for(1ms);
    }
  }
  EXPECT_EQ(segments.size(), 20U);
}

}  // namespace
}  // namespace apo::dds
