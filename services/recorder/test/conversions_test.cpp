// Channel metadata <-> QoS, the topic table as the recorder sees it, CDR <-> JSON.

#include "conversions.hpp"

#include <algorithm>

#include <gtest/gtest.h>

#include "apo/dds/topics.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"

namespace apo::recorder {
namespace {

namespace fdds = eprosima::fastdds::dds;

TEST(ConversionsTest, EveryPipelineTopicIsKnownWithItsTypeAndKey) {
  const auto topics = pipeline_topics();
  ASSERT_EQ(topics.size(), 9u);
  EXPECT_EQ(topics.front().name, "apo/camera/image");
  EXPECT_EQ(topics.front().type_name, "apo::msg::Image");
  EXPECT_FALSE(topics.front().keyed);
  const auto model = pipeline_topic("apo/world/model");
  ASSERT_TRUE(model.has_value());
  EXPECT_TRUE(model->keyed);
  EXPECT_EQ(model->qos, dds::QosPreset::kState);
  EXPECT_FALSE(pipeline_topic("apo/nothing").has_value());
  EXPECT_NE(pipeline_topic_names().find("apo/status"), std::string::npos);
}

TEST(ConversionsTest, ChannelMetadataReplaysWithTheSameQos) {
  for (const TopicSpec& t : pipeline_topics()) {
    const StringMap m = channel_metadata(t);
    EXPECT_EQ(m.at("qos_preset"), dds::to_string(t.qos));
    EXPECT_EQ(m.at("dds_type"), t.type_name);
    const fdds::DataWriterQos want = dds::writer_qos(t.qos);
    std::string text;
    const fdds::DataWriterQos got = replay_writer_qos(m, &text);
    EXPECT_EQ(got.reliability().kind, want.reliability().kind) << t.name;
    EXPECT_EQ(got.durability().kind, want.durability().kind) << t.name;
    EXPECT_EQ(got.history().depth, want.history().depth) << t.name;
    EXPECT_EQ(got.liveliness().lease_duration, want.liveliness().lease_duration) << t.name;
    EXPECT_NE(text.find(std::string(dds::to_string(t.qos))), std::string::npos) << text;
  }
  const StringMap camera = channel_metadata(*pipeline_topic("apo/camera/image"));
  EXPECT_EQ(camera.at("reliability"), "best_effort");
  EXPECT_EQ(camera.at("durability"), "volatile");
  EXPECT_EQ(camera.at("history_depth"), "4");
  EXPECT_EQ(channel_metadata(*pipeline_topic("apo/world/model")).at("durability"),
            "transient_local");
}

TEST(ConversionsTest, MetadataWithoutAPresetStillGivesItsQos) {
  const fdds::DataWriterQos q = replay_writer_qos(
      {{"reliability", "best_effort"}, {"durability", "transient_local"}, {"history_depth", "7"}});
  EXPECT_EQ(q.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(q.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(q.history().depth, 7);
  const fdds::DataWriterQos d = replay_writer_qos({});
  EXPECT_EQ(d.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(d.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
}

TEST(ConversionsTest, PacedWritersAreReliableKeepAllWithAFewUnacknowledgedSamples) {
  for (const TopicSpec& t : pipeline_topics()) {
    std::string text;
    const fdds::DataWriterQos recorded = replay_writer_qos(channel_metadata(t), &text);
    const fdds::DataWriterQos q = paced_writer_qos(recorded, 2.5, &text);
    EXPECT_EQ(q.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS) << t.name;
    EXPECT_EQ(q.reliability().max_blocking_time, eprosima::fastrtps::Duration_t(2.5)) << t.name;
    EXPECT_EQ(q.history().kind, fdds::KEEP_ALL_HISTORY_QOS) << t.name;
    EXPECT_EQ(q.resource_limits().max_samples_per_instance, kPacedWindow) << t.name;
    EXPECT_EQ(q.resource_limits().max_instances,
              std::max(recorded.resource_limits().max_instances, 1))
        << t.name;
    EXPECT_EQ(q.resource_limits().max_samples, kPacedWindow * q.resource_limits().max_instances);
    EXPECT_EQ(q.reliable_writer_qos().times.heartbeatPeriod,
              eprosima::fastrtps::Duration_t(kPacedHeartbeatS));
    // Transient local matches the readers a volatile writer matches (and more); liveliness
    // stays as recorded.
    EXPECT_EQ(q.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS) << t.name;
    EXPECT_EQ(q.liveliness().kind, recorded.liveliness().kind) << t.name;
    EXPECT_EQ(q.liveliness().lease_duration, recorded.liveliness().lease_duration) << t.name;
    EXPECT_NE(text.find(" -> reliable, transient_local, keep all (8 unacknowledged"),
              std::string::npos)
        << text;
  }
}

TEST(ConversionsTest, LosslessReadersAreReliableKeepAllWithoutLimits) {
  const fdds::DataReaderQos q = lossless_reader_qos(dds::QosPreset::kSensorData);
  EXPECT_EQ(q.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(q.history().kind, fdds::KEEP_ALL_HISTORY_QOS);
  EXPECT_EQ(q.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
  EXPECT_EQ(q.resource_limits().max_samples, 0);
  EXPECT_EQ(lossless_reader_qos(dds::QosPreset::kState).durability().kind,
            fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
}

TEST(ConversionsTest, RecordingReadersKeepAtLeastTheRecordingDepth) {
  const fdds::DataReaderQos q = recording_reader_qos(dds::QosPreset::kSensorData);
  EXPECT_EQ(q.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(q.history().depth, kRecordingDepth);
  const fdds::DataReaderQos s = recording_reader_qos(dds::QosPreset::kState);
  EXPECT_EQ(s.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(s.resource_limits().max_samples, kRecordingDepth * 4096);
}

TEST(ConversionsTest, CdrRoundTripsAndDecodesToJson) {
  const auto world = msg::testing::sample<msg::WorldModel>();
  const auto bytes = to_cdr(world);
  ASSERT_GE(bytes.size(), 4u);
  EXPECT_EQ(bytes[0], 0x00);
  EXPECT_EQ(bytes[1], 0x01);  // CDR little endian
  msg::WorldModel back;
  ASSERT_TRUE(from_cdr(bytes, back));
  EXPECT_TRUE(back == world);
  const auto json = cdr_to_json("apo::msg::WorldModel", bytes);
  ASSERT_TRUE(json.has_value());
  EXPECT_EQ(*json, msg::to_json(world));
  EXPECT_FALSE(cdr_to_json("apo::msg::Nothing", bytes).has_value());
  const std::vector<std::uint8_t> garbage = {0, 1, 0, 0, 0xff, 0xff, 0xff, 0x7f};
  EXPECT_FALSE(cdr_to_json("apo::msg::WorldModel", garbage).has_value());
}

}  // namespace
}  // namespace apo::recorder
