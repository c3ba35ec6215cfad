#pragma once

/// A typed DataWriter on one of the pipeline's topics, with the topic's QoS preset.

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/publisher/DataWriter.hpp>

#include "apo/dds/participant.hpp"
#include "apo/dds/topics.hpp"

namespace apo::dds {

template <msg::Message T>
class Writer {
 public:
  Writer(Participant& participant, const Topic<T>& topic)
      : participant_(participant),
        name_(topic.name),
        type_(new typename msg::MessageTraits<T>::PubSubType()) {
    auto& dds_topic = participant.topic(topic.name, type_);
    writer_ = participant.publisher().create_datawriter(&dds_topic, writer_qos(topic.qos));
    if (writer_ == nullptr) {
      throw std::runtime_error("cannot create a writer on " + name_);
    }
  }
  ~Writer() { participant_.publisher().delete_datawriter(writer_); }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  /// Publishes `sample`; throws std::runtime_error if the middleware refuses it. Samples are not
  /// validated here: readers validate everything they take (the contract's single check), and a
  /// writer-side pass would double the cost of a 1.2 MB image.
  void write(const T& sample) {
    if (!writer_->write(const_cast<T*>(&sample))) {
      throw std::runtime_error("Fast DDS refused a sample on " + name_);
    }
    participant_.health().count_published();
  }

  int matched_readers() const {
    eprosima::fastdds::dds::PublicationMatchedStatus status;
    writer_->get_publication_matched_status(status);
    return status.current_count;
  }

  /// Waits until at least n readers matched, at most `timeout`; true if they did.
  bool wait_for_readers(int n, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (matched_readers() < n) {
      if (std::chrono::steady_clock::now() >= deadline) {
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  /// Waits until every matched reliable reader acknowledged everything written.
  bool wait_for_acknowledgments(std::chrono::milliseconds timeout) {
    return writer_->wait_for_acknowledgments(
               eprosima::fastrtps::Duration_t(static_cast<double>(timeout.count()) / 1e3)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }

  const std::string& topic_name() const { return name_; }
  eprosima::fastdds::dds::DataWriter& get() { return *writer_; }

 private:
  Participant& participant_;
  std::string name_;
  eprosima::fastdds::dds::TypeSupport type_;
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
};

}  // namespace apo::dds
