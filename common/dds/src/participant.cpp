#include "apo/dds/participant.hpp"

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include "loopback_profile.hpp"

namespace apo::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

const char* env(const char* name) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? value : nullptr;
}

// XML profiles are process-wide in Fast DDS and loading the same file twice is an error, so the
// first participant of a process decides which profile applies.
std::mutex g_profile_mutex;
std::string g_loaded_profile;  // "" = not yet loaded

void load_profile(const DdsOptions& options) {
  std::lock_guard lock(g_profile_mutex);
  std::string wanted = options.profile_file;
  if (wanted.empty() && env("APO_FASTDDS_PROFILE") != nullptr) {
    wanted = env("APO_FASTDDS_PROFILE");
  }
  if (wanted.empty() && env("FASTRTPS_DEFAULT_PROFILES_FILE") != nullptr) {
    wanted = "(FASTRTPS_DEFAULT_PROFILES_FILE)";  // Fast DDS loads it when the factory starts
  }
  if (wanted.empty()) {
    wanted = "(compiled-in loopback profile)";
  }
  if (!g_loaded_profile.empty()) {
    if (g_loaded_profile != wanted) {
      throw std::runtime_error("Fast DDS profile " + g_loaded_profile +
                               " is already loaded in this process; cannot switch to " + wanted);
    }
    return;
  }
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // Loads the environment's default XML first (FASTRTPS_DEFAULT_PROFILES_FILE), once.
  factory->load_profiles();
  if (wanted == "(compiled-in loopback profile)") {
    const std::string xml(kLoopbackProfileXml);
    if (factory->load_XML_profiles_string(xml.c_str(), xml.size()) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot load the compiled-in loopback Fast DDS profile");
    }
  } else if (wanted.front() != '(') {
    if (factory->load_XML_profiles_file(wanted) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot load Fast DDS profile file '" + wanted +
                               "' (missing, unreadable or not a valid profile)");
    }
  }
  // Loading a profile does not change the factory's default participant QoS; resetting it to
  // PARTICIPANT_QOS_DEFAULT re-reads the default profile of everything loaded so far.
  factory->set_default_participant_qos(fdds::PARTICIPANT_QOS_DEFAULT);
  g_loaded_profile = wanted;
}

}  // namespace

int parse_domain_id(std::string_view text, std::string_view source) {
  int value = -1;
  std::size_t used = 0;
  try {
    value = std::stoi(std::string(text), &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || value < 0 || value > 232) {
    throw std::invalid_argument(std::string(source) + ": domain id '" + std::string(text) +
                                "' is not an integer in [0, 232]");
  }
  return value;
}

DdsOptions dds_options_from_environment() {
  DdsOptions options;
  if (const char* domain = env("APO_DOMAIN_ID")) {
    options.domain_id = parse_domain_id(domain, "APO_DOMAIN_ID");
  }
  if (const char* profile = env("APO_FASTDDS_PROFILE")) {
    options.profile_file = profile;
  }
  return options;
}

void Health::count_invalid(std::string error) {
  dropped_invalid_.fetch_add(1, std::memory_order_relaxed);
  record_error(std::move(error));
}

void Health::record_error(std::string error) {
  std::lock_guard lock(mutex_);
  last_error_ = std::move(error);
  last_error_stamp_ns_ = now_ns();
}

Health::Snapshot Health::snapshot() const {
  Snapshot s;
  s.received = received_.load(std::memory_order_relaxed);
  s.published = published_.load(std::memory_order_relaxed);
  s.dropped_invalid = dropped_invalid_.load(std::memory_order_relaxed);
  std::lock_guard lock(mutex_);
  s.last_error = last_error_;
  s.last_error_stamp_ns = last_error_stamp_ns_;
  return s;
}

Participant::Participant(std::string name, const DdsOptions& options,
                         fdds::DomainParticipantListener* listener)
    : name_(std::move(name)), domain_id_(options.domain_id) {
  load_profile(options);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // The default QoS is the loaded profile's default participant profile; a QoS built from scratch
  // would silently ignore it (and multicast on every interface).
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (qos.transport().use_builtin_transports && env("APO_ALLOW_BUILTIN_TRANSPORTS") == nullptr) {
    throw std::runtime_error(
        "the Fast DDS profile in use enables the builtin transports, whose discovery multicasts "
        "on every network interface; use a profile with <useBuiltinTransports>false</...> such as "
        "deploy/fastdds/loopback.xml, or set APO_ALLOW_BUILTIN_TRANSPORTS=1 deliberately");
  }
  qos.name(name_);
  participant_ = factory->create_participant(domain_id_, qos, listener);
  if (participant_ == nullptr) {
    throw std::runtime_error("cannot create DDS participant '" + name_ + "' on domain " +
                             std::to_string(domain_id_));
  }
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    factory->delete_participant(participant_);
    throw std::runtime_error("cannot create publisher/subscriber of participant '" + name_ + "'");
  }
}

Participant::~Participant() {
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Topic& Participant::topic(std::string_view name, const fdds::TypeSupport& type) {
  std::lock_guard lock(topics_mutex_);
  if (const auto it = topics_.find(name); it != topics_.end()) {
    if (it->second->get_type_name() != type.get_type_name()) {
      throw std::runtime_error("topic '" + std::string(name) + "' already has type " +
                               it->second->get_type_name() + ", not " + type.get_type_name());
    }
    return *it->second;
  }
  fdds::TypeSupport registered = type;
  if (registered.register_type(participant_) != ReturnCode_t::RETCODE_OK &&
      participant_->find_type(type.get_type_name()).empty()) {
    throw std::runtime_error("cannot register type " + type.get_type_name());
  }
  fdds::Topic* topic =
      participant_->create_topic(std::string(name), type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (topic == nullptr) {
    throw std::runtime_error("cannot create topic '" + std::string(name) + "'");
  }
  topics_.emplace(std::string(name), topic);
  return *topic;
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

}  // namespace apo::dds
