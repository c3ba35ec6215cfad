#pragma once

/// A typed DataReader on one of the pipeline's topics, with the topic's QoS preset. take() returns
/// only valid samples: a sample that fails its validator is logged, counted in the participant's
/// Health (reported on apo/status) and dropped.

#include <chrono>
#include <iostream>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include <fastdds/dds/core/condition/StatusCondition.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "apo/dds/participant.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/validate.hpp"

namespace apo::dds {

template <msg::Message T>
class Reader {
 public:
  Reader(Participant& participant, const Topic<T>& topic)
      : participant_(participant),
        name_(topic.name),
        type_(new typename msg::MessageTraits<T>::PubSubType()) {
    auto& dds_topic = participant.topic(topic.name, type_);
    reader_ = participant.subscriber().create_datareader(&dds_topic, reader_qos(topic.qos));
    if (reader_ == nullptr) {
      throw std::runtime_error("cannot create a reader on " + name_);
    }
    reader_->get_statuscondition().set_enabled_statuses(
        eprosima::fastdds::dds::StatusMask::data_available());
  }
  ~Reader() { participant_.subscriber().delete_datareader(reader_); }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  /// Takes the next valid sample into `out` (reusing its storage, which matters for megabyte
  /// images); false if none is waiting. Fills `info` when given.
  bool take(T& out, eprosima::fastdds::dds::SampleInfo* info = nullptr) {
    eprosima::fastdds::dds::SampleInfo local_info;
    eprosima::fastdds::dds::SampleInfo& i = info != nullptr ? *info : local_info;
    while (reader_->take_next_sample(&out, &i) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      if (!i.valid_data) {
        continue;  // an instance state change (writer gone, instance disposed): no data
      }
      if (const msg::Validation v = msg::validate(out); !v.ok()) {
        const std::string error = "dropped invalid sample on " + name_ + ": " + v.error;
        std::cerr << "[warn] " << error << '\n';
        participant_.health().count_invalid(error);
        continue;
      }
      participant_.health().count_received();
      return true;
    }
    return false;
  }

  /// The next valid sample, if any.
  std::optional<T> take() {
    T sample;
    if (take(sample)) {
      return sample;
    }
    return std::nullopt;
  }

  /// Triggers while samples are waiting; attach it to a WaitSet (see Loop).
  eprosima::fastdds::dds::StatusCondition& condition() { return reader_->get_statuscondition(); }

  int matched_writers() const {
    eprosima::fastdds::dds::SubscriptionMatchedStatus status;
    reader_->get_subscription_matched_status(status);
    return status.current_count;
  }

  /// Matched writers whose liveliness lease has not expired.
  int alive_writers() const {
    eprosima::fastdds::dds::LivelinessChangedStatus status;
    reader_->get_liveliness_changed_status(status);
    return status.alive_count;
  }

  /// Waits until at least n writers matched, at most `timeout`; true if they did.
  bool wait_for_writers(int n, std::chrono::milliseconds timeout) const {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    while (matched_writers() < n) {
      if (std::chrono::steady_clock::now() >= deadline) {
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return true;
  }

  const std::string& topic_name() const { return name_; }
  eprosima::fastdds::dds::DataReader& get() { return *reader_; }

 private:
  Participant& participant_;
  std::string name_;
  eprosima::fastdds::dds::TypeSupport type_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
};

}  // namespace apo::dds
