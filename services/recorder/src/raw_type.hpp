#pragma once

// Raw CDR on the wire: a TopicDataType whose samples are the serialized bytes themselves (the
// 4-byte encapsulation header included), registered under the real type's name so it matches the
// pipeline's writers and readers. The recorder takes samples as they arrived and the player
// writes them back unchanged. For keyed types the key is computed by the generated type.

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/TopicDataType.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "apo/dds/participant.hpp"

namespace apo::recorder {

struct RawSample {
  std::vector<std::uint8_t> bytes;
};

class RawPubSubType : public eprosima::fastdds::dds::TopicDataType {
 public:
  // `generated` (may be null) is the fastddsgen type of `type_name`: it sizes buffers and, for
  // keyed types, computes instance keys.
  RawPubSubType(const std::string& type_name,
                std::unique_ptr<eprosima::fastdds::dds::TopicDataType> generated);
  ~RawPubSubType() override;
  RawPubSubType(const RawPubSubType&) = delete;
  RawPubSubType& operator=(const RawPubSubType&) = delete;
  RawPubSubType(RawPubSubType&&) = delete;
  RawPubSubType& operator=(RawPubSubType&&) = delete;

  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override;
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override;
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override;
  void* createData() override;
  void deleteData(void* data) override;
  bool getKey(void* data, eprosima::fastrtps::rtps::InstanceHandle_t* handle,
              bool force_md5) override;

  bool keyed() const { return m_isGetKeyDefined; }

 private:
  std::unique_ptr<eprosima::fastdds::dds::TopicDataType> generated_;
  std::mutex key_mutex_;  // getKey may run on several middleware threads
  void* key_sample_ = nullptr;
};

// The fastddsgen type of a pipeline type name ("apo::msg::Image"); null if it is not one.
std::unique_ptr<eprosima::fastdds::dds::TopicDataType> generated_type(std::string_view type_name);

// A TypeSupport holding a RawPubSubType for `type_name`.
eprosima::fastdds::dds::TypeSupport raw_type_support(const std::string& type_name);

// A DataReader of raw samples. Its participant must register only raw types (a participant
// holds one type per name, and a generated one there would hand this reader the wrong samples).
class RawReader {
 public:
  RawReader(dds::Participant& participant, const std::string& topic,
            const eprosima::fastdds::dds::TypeSupport& type,
            const eprosima::fastdds::dds::DataReaderQos& qos);
  ~RawReader();
  RawReader(const RawReader&) = delete;
  RawReader& operator=(const RawReader&) = delete;
  RawReader(RawReader&&) = delete;
  RawReader& operator=(RawReader&&) = delete;

  // The next sample with data (instance state changes are skipped); false if none is waiting.
  bool take(RawSample& out, eprosima::fastdds::dds::SampleInfo& info);
  eprosima::fastdds::dds::StatusCondition& condition() { return reader_->get_statuscondition(); }
  int matched_writers() const;
  const std::string& topic() const { return topic_; }

 private:
  dds::Participant& participant_;
  std::string topic_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

// A DataWriter of raw samples (same rule on its participant as RawReader).
class RawWriter {
 public:
  RawWriter(dds::Participant& participant, const std::string& topic,
            const eprosima::fastdds::dds::TypeSupport& type,
            const eprosima::fastdds::dds::DataWriterQos& qos);
  ~RawWriter();
  RawWriter(const RawWriter&) = delete;
  RawWriter& operator=(const RawWriter&) = delete;
  RawWriter(RawWriter&&) = delete;
  RawWriter& operator=(RawWriter&&) = delete;

  // False if the write timed out: a reliable keep-all writer's history stayed full of samples
  // its reliable readers had not acknowledged for the QoS's max_blocking_time (the sample is
  // not sent). @throws std::runtime_error if the middleware refuses the sample otherwise (for a
  // keyed type: also if the bytes do not decode, so no key can be computed).
  bool write(RawSample& sample);
  int matched_readers() const;
  bool reliable() const { return reliable_; }
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout);
  const std::string& topic() const { return topic_; }

 private:
  dds::Participant& participant_;
  std::string topic_;
  bool reliable_ = false;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace apo::recorder
