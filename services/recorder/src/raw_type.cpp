#include "raw_type.hpp"

#include <cstring>
#include <stdexcept>

#include "apo/dds/topics.hpp"

namespace apo::recorder {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::InstanceHandle_t;
using eprosima::fastrtps::rtps::SerializedPayload_t;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

// Buffers start this large when the generated type gives no better hint.
constexpr std::uint32_t kDefaultTypeSize = 1024;

}  // namespace

RawPubSubType::RawPubSubType(const std::string& type_name,
                             std::unique_ptr<fdds::TopicDataType> generated)
    : generated_(std::move(generated)) {
  setName(type_name.c_str());
  m_typeSize = generated_ != nullptr ? generated_->m_typeSize : kDefaultTypeSize;
  m_isGetKeyDefined = generated_ != nullptr && generated_->m_isGetKeyDefined;
  // Like the generated types (built without -typeobject): no type object on the wire, so
  // endpoints match by type name exactly as the pipeline's own do.
  auto_fill_type_object(false);
  auto_fill_type_information(false);
  if (m_isGetKeyDefined) {
    key_sample_ = generated_->createData();
  }
}

RawPubSubType::~RawPubSubType() {
  if (key_sample_ != nullptr) {
    generated_->deleteData(key_sample_);
  }
}

bool RawPubSubType::serialize(void* data, SerializedPayload_t* payload) {
  const auto& bytes = static_cast<RawSample*>(data)->bytes;
  if (bytes.size() > payload->max_size || bytes.size() < 4) {
    return false;
  }
  std::memcpy(payload->data, bytes.data(), bytes.size());
  payload->length = static_cast<std::uint32_t>(bytes.size());
  // The representation identifier's second byte: 0x00 big endian, 0x01 little endian.
  payload->encapsulation = (bytes[1] & 1) != 0 ? CDR_LE : CDR_BE;
  return true;
}

bool RawPubSubType::deserialize(SerializedPayload_t* payload, void* data) {
  auto& bytes = static_cast<RawSample*>(data)->bytes;
  bytes.assign(payload->data, payload->data + payload->length);
  return true;
}

std::function<std::uint32_t()> RawPubSubType::getSerializedSizeProvider(void* data) {
  return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->bytes.size()); };
}

void* RawPubSubType::createData() { return new RawSample(); }

void RawPubSubType::deleteData(void* data) { delete static_cast<RawSample*>(data); }

bool RawPubSubType::getKey(void* data, InstanceHandle_t* handle, bool force_md5) {
  if (!m_isGetKeyDefined) {
    return false;
  }
  auto& bytes = static_cast<RawSample*>(data)->bytes;
  std::lock_guard lock(key_mutex_);
  // The generated type decodes the bytes (into a sample kept for this) and computes the key.
  SerializedPayload_t payload;
  payload.data = bytes.data();
  payload.length = static_cast<std::uint32_t>(bytes.size());
  payload.max_size = payload.length;
  bool ok = false;
  try {
    ok = generated_->deserialize(&payload, key_sample_) &&
         generated_->getKey(key_sample_, handle, force_md5);
  } catch (...) {
    ok = false;  // malformed bytes: Fast CDR throws on more than running out of data
  }
  payload.data = nullptr;  // not ours to free
  return ok;
}

std::unique_ptr<fdds::TopicDataType> generated_type(std::string_view type_name) {
  std::unique_ptr<fdds::TopicDataType> out;
  dds::for_each_topic([&](const auto& topic) {
    using T = typename std::decay_t<decltype(topic)>::Type;
    if (out == nullptr && type_name == msg::MessageTraits<T>::kName) {
      out = std::make_unique<typename msg::MessageTraits<T>::PubSubType>();
    }
  });
  return out;
}

fdds::TypeSupport raw_type_support(const std::string& type_name) {
  return fdds::TypeSupport(new RawPubSubType(type_name, generated_type(type_name)));
}

RawReader::RawReader(dds::Participant& participant, const std::string& topic,
                     const fdds::TypeSupport& type, const fdds::DataReaderQos& qos)
    : participant_(participant), topic_(topic) {
  auto& dds_topic = participant.topic(topic, type);
  reader_ = participant.subscriber().create_datareader(&dds_topic, qos);
  if (reader_ == nullptr) {
    throw std::runtime_error("cannot create a raw reader on " + topic);
  }
  reader_->get_statuscondition().set_enabled_statuses(fdds::StatusMask::data_available());
}

RawReader::~RawReader() { participant_.subscriber().delete_datareader(reader_); }

bool RawReader::take(RawSample& out, fdds::SampleInfo& info) {
  while (reader_->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) {
      return true;
    }
  }
  return false;
}

int RawReader::matched_writers() const {
  fdds::SubscriptionMatchedStatus status;
  reader_->get_subscription_matched_status(status);
  return status.current_count;
}

RawWriter::RawWriter(dds::Participant& participant, const std::string& topic,
                     const fdds::TypeSupport& type, const fdds::DataWriterQos& qos)
    : participant_(participant),
      topic_(topic),
      reliable_(qos.reliability().kind == fdds::RELIABLE_RELIABILITY_QOS) {
  auto& dds_topic = participant.topic(topic, type);
  writer_ = participant.publisher().create_datawriter(&dds_topic, qos);
  if (writer_ == nullptr) {
    throw std::runtime_error("cannot create a raw writer on " + topic);
  }
}

RawWriter::~RawWriter() { participant_.publisher().delete_datawriter(writer_); }

bool RawWriter::write(RawSample& sample) {
  const ReturnCode_t code = writer_->write(&sample, fdds::HANDLE_NIL);
  if (code == ReturnCode_t::RETCODE_TIMEOUT) {
    return false;
  }
  if (code != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("Fast DDS refused a sample on " + topic_ + " (return code " +
                             std::to_string(code()) + ")");
  }
  participant_.health().count_published();
  return true;
}

int RawWriter::matched_readers() const {
  fdds::PublicationMatchedStatus status;
  writer_->get_publication_matched_status(status);
  return status.current_count;
}

bool RawWriter::wait_for_acknowledgments(std::chrono::milliseconds timeout) {
  return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(
             static_cast<double>(timeout.count()) / 1e3)) == ReturnCode_t::RETCODE_OK;
}

}  // namespace apo::recorder
