#pragma once

/// RAII ownership of one Fast DDS DomainParticipant per process, with the project's transport
/// rules applied: unless told otherwise, every participant uses the loopback profile
/// (deploy/fastdds/loopback.xml, compiled in): shared memory plus UDPv4 on 127.0.0.1, no multicast.

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

namespace apo::dds {

/// Where to find the DDS domain and which Fast DDS profile to use.
struct DdsOptions {
  int domain_id = 0;
  /// Fast DDS XML profile file; empty = $APO_FASTDDS_PROFILE, else $FASTRTPS_DEFAULT_PROFILES_FILE
  /// (which Fast DDS loads itself), else the compiled-in loopback profile.
  std::string profile_file;
};

/// Options from the environment: APO_DOMAIN_ID and APO_FASTDDS_PROFILE. Throws on a malformed
/// domain id.
DdsOptions dds_options_from_environment();

/// Throws std::invalid_argument unless 0 <= domain_id <= 232 (the RTPS port mapping limit).
int parse_domain_id(std::string_view text, std::string_view source);

/// Counters and the last error of a process, reported in its heartbeat. Thread-safe.
class Health {
 public:
  struct Snapshot {
    std::uint64_t received = 0;
    std::uint64_t published = 0;
    std::uint64_t dropped_invalid = 0;
    std::string last_error;
    std::uint64_t last_error_stamp_ns = 0;
  };

  void count_received() { received_.fetch_add(1, std::memory_order_relaxed); }
  void count_published() { published_.fetch_add(1, std::memory_order_relaxed); }
  /// Counts a dropped sample and records why.
  void count_invalid(std::string error);
  void record_error(std::string error);
  Snapshot snapshot() const;

 private:
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> published_{0};
  std::atomic<std::uint64_t> dropped_invalid_{0};
  mutable std::mutex mutex_;
  std::string last_error_;
  std::uint64_t last_error_stamp_ns_ = 0;
};

class Participant {
 public:
  /// Creates the participant named `name` (visible in discovery). Throws std::runtime_error when
  /// the profile cannot be loaded, the profile would enable Fast DDS's builtin transports (which
  /// multicast discovery on every interface) without APO_ALLOW_BUILTIN_TRANSPORTS=1, or creation
  /// fails.
  /// `listener` (optional, not owned) receives discovery callbacks, for introspection tools.
  Participant(std::string name, const DdsOptions& options,
              eprosima::fastdds::dds::DomainParticipantListener* listener = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  const std::string& name() const { return name_; }
  int domain_id() const { return domain_id_; }
  eprosima::fastdds::dds::DomainParticipant& get() { return *participant_; }
  eprosima::fastdds::dds::Publisher& publisher() { return *publisher_; }
  eprosima::fastdds::dds::Subscriber& subscriber() { return *subscriber_; }
  Health& health() { return health_; }

  /// The topic named `name` of type `type`, registering the type and creating the topic on first
  /// use. Throws if the name is already used with another type.
  eprosima::fastdds::dds::Topic& topic(std::string_view name,
                                       const eprosima::fastdds::dds::TypeSupport& type);

 private:
  std::string name_;
  int domain_id_ = 0;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, eprosima::fastdds::dds::Topic*, std::less<>> topics_;
  std::mutex topics_mutex_;
  Health health_;
};

/// Nanoseconds since the Unix epoch (system clock), for headers.
std::uint64_t now_ns();

}  // namespace apo::dds
