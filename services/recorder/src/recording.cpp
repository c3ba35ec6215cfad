#include "recording.hpp"

#include <unistd.h>

#include <algorithm>
#include <climits>
#include <iostream>
#include <stdexcept>

#include <fastdds/dds/core/condition/WaitSet.hpp>

#include "apo/recorder/schema.hpp"

namespace apo::recorder {

namespace fdds = eprosima::fastdds::dds;
using Clock = std::chrono::steady_clock;

namespace {

// After a write error (disk full, ...) a new file is tried this much later.
constexpr auto kRetryAfterError = std::chrono::seconds(5);

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

std::string host_name() {
  char buffer[HOST_NAME_MAX + 1] = {};
  return gethostname(buffer, sizeof(buffer) - 1) == 0 ? buffer : "unknown";
}

}  // namespace

RecordingOptions recording_options(const RecorderParams& params,
                                   const std::filesystem::path& directory) {
  RecordingOptions o;
  o.topics = params.topics;
  o.directory = directory;
  o.prefix = params.file_prefix;
  o.mcap.compression = params.compression;
  o.mcap.compression_level = params.compression_level;
  o.mcap.chunk_size = params.chunk_size_bytes;
  o.chunk_duration_s = params.chunk_duration_s;
  o.split_size_bytes = params.split_size_bytes;
  o.split_duration_s = params.split_duration_s;
  return o;
}

std::vector<TopicSpec> resolve_topics(const std::vector<std::string>& names) {
  if (names.empty()) {
    return pipeline_topics();
  }
  std::vector<TopicSpec> out;
  for (const std::string& name : names) {
    auto spec = pipeline_topic(name);
    if (!spec) {
      throw std::invalid_argument("unknown topic '" + name + "' (known: " + pipeline_topic_names() +
                                  ")");
    }
    const bool duplicate =
        std::any_of(out.begin(), out.end(), [&](const TopicSpec& t) { return t.name == name; });
    if (!duplicate) {
      out.push_back(std::move(*spec));
    }
  }
  return out;
}

Recorder::Recorder(const dds::DdsOptions& dds, const std::string& participant_name,
                   RecordingOptions options, dds::Health* health, std::function<void()> on_finished)
    : options_(std::move(options)), health_(health), on_finished_(std::move(on_finished)) {
  const std::vector<TopicSpec> topics = resolve_topics(options_.topics);
  participant_ = std::make_unique<dds::Participant>(participant_name, dds);
  for (const TopicSpec& topic : topics) {
    auto [it, inserted] = types_.try_emplace(topic.type_name);
    if (inserted) {
      it->second = raw_type_support(topic.type_name);
    }
    Channel c;
    c.topic = topic;
    c.reader = std::make_unique<RawReader>(*participant_, topic.name, it->second,
                                           recording_reader_qos(topic.qos));
    channels_.push_back(std::move(c));
  }
  open_file();
  if (writer_ == nullptr) {
    throw std::runtime_error(last_error_);
  }
  thread_ = std::thread([this] { run(); });
}

Recorder::~Recorder() { stop(); }

void Recorder::stop() {
  stop_ = true;
  stop_guard_.set_trigger_value(true);
  if (thread_.joinable()) {
    thread_.join();
  }
  close_file();
}

std::vector<std::filesystem::path> Recorder::files() const {
  std::lock_guard lock(files_mutex_);
  return files_;
}

int Recorder::matched_writers(const std::string& topic) const {
  for (const Channel& c : channels_) {
    if (c.topic.name == topic) {
      return c.reader->matched_writers();
    }
  }
  return 0;
}

void Recorder::fail(const std::string& what) {
  last_error_ = what;
  std::cerr << "[error] " << what << '\n';
  if (health_ != nullptr) {
    health_->record_error(what);
  }
}

void Recorder::open_file() {
  std::filesystem::path path;
  try {
    if (!options_.output.empty()) {
      path = file_index_ == 0 ? options_.output : split_path(options_.output, file_index_);
    } else {
      std::filesystem::create_directories(options_.directory);
      path = recording_path(options_.directory, options_.prefix, dds::now_ns());
    }
    auto writer = std::make_unique<McapWriter>(path, options_.mcap);
    // One schema per type, one channel per topic, all before the first message.
    std::map<std::string, std::uint16_t> schemas;
    for (Channel& c : channels_) {
      auto [it, inserted] = schemas.try_emplace(c.topic.type_name, 0);
      if (inserted) {
        const auto idl = omgidl_schema(c.topic.type_name);
        it->second = idl ? writer->add_schema(c.topic.type_name, "omgidl", *idl) : 0;
      }
      c.channel_id =
          writer->add_channel(it->second, c.topic.name, "cdr", channel_metadata(c.topic));
      c.sequence = 0;
    }
    std::string topics;
    for (const Channel& c : channels_) {
      topics += (topics.empty() ? "" : " ") + c.topic.name;
    }
    writer->write_metadata({"apo.recording",
                            {{"host", host_name()},
                             {"domain_id", std::to_string(participant_->domain_id())},
                             {"participant", participant_->name()},
                             {"topics", topics},
                             {"file_index", std::to_string(file_index_)}}});
    writer_ = std::move(writer);
    file_started_ = Clock::now();
    ++file_index_;
    std::lock_guard lock(files_mutex_);
    files_.push_back(path);
  } catch (const std::exception& e) {
    fail("cannot open recording " + path.string() + ": " + e.what());
    writer_.reset();
    retry_at_ = Clock::now() + kRetryAfterError;
  }
}

void Recorder::close_file() {
  if (writer_ == nullptr) {
    return;
  }
  try {
    writer_->close();
  } catch (const McapError& e) {
    fail(e.what());
  }
  writer_.reset();
}

void Recorder::run() {
  fdds::WaitSet wait_set;
  for (Channel& c : channels_) {
    wait_set.attach_condition(c.reader->condition());
  }
  wait_set.attach_condition(stop_guard_);
  fdds::ConditionSeq triggered;
  while (!stop_) {
    auto deadline = Clock::now() + std::chrono::seconds(1);
    if (writer_ != nullptr && writer_->chunk_messages() > 0) {
      deadline = std::min(deadline, chunk_deadline_);
    }
    const double wait_s =
        std::max(std::chrono::duration<double>(deadline - Clock::now()).count(), 0.0);
    wait_set.wait(triggered, eprosima::fastrtps::Duration_t(wait_s));
    for (Channel& c : channels_) {
      drain(c);
      if (stop_) {
        break;
      }
    }
    try {
      if (writer_ != nullptr && writer_->chunk_messages() > 0 && Clock::now() >= chunk_deadline_) {
        writer_->flush_chunk();
      }
      if (writer_ != nullptr &&
          ((options_.split_size_bytes != 0 &&
            writer_->file_size() + writer_->chunk_bytes() >= options_.split_size_bytes) ||
           (options_.split_duration_s > 0 &&
            Clock::now() - file_started_ >= seconds(options_.split_duration_s)))) {
        close_file();
        open_file();
      }
    } catch (const McapError& e) {
      fail(e.what());
      writer_.reset();
      retry_at_ = Clock::now() + kRetryAfterError;
    }
  }
  for (Channel& c : channels_) {
    wait_set.detach_condition(c.reader->condition());
  }
  wait_set.detach_condition(stop_guard_);
}

void Recorder::drain(Channel& c) {
  fdds::SampleInfo info;
  while (!stop_ && c.reader->take(sample_, info)) {
    if (writer_ == nullptr) {
      if (Clock::now() < retry_at_) {
        continue;  // no file to write to: the sample is lost (and the error was reported)
      }
      open_file();
      if (writer_ == nullptr) {
        continue;
      }
    }
    const std::int64_t received = info.reception_timestamp.to_ns();
    const std::uint64_t log_time =
        received > 0 ? static_cast<std::uint64_t>(received) : dds::now_ns();
    const std::int64_t sent = info.source_timestamp.to_ns();
    const std::uint64_t publish_time = sent > 0 ? static_cast<std::uint64_t>(sent) : log_time;
    try {
      if (writer_->chunk_messages() == 0) {
        chunk_deadline_ = Clock::now() + seconds(options_.chunk_duration_s);
      }
      writer_->write({c.channel_id, ++c.sequence, log_time, publish_time}, sample_.bytes);
    } catch (const McapError& e) {
      fail(e.what());
      writer_.reset();
      retry_at_ = Clock::now() + kRetryAfterError;
      continue;
    }
    if (health_ != nullptr) {
      health_->count_received();
    }
    const std::uint64_t n = messages_.fetch_add(1) + 1;
    if (options_.max_messages != 0 && n >= options_.max_messages) {
      stop_ = true;
      if (on_finished_) {
        on_finished_();
      }
    }
  }
}

}  // namespace apo::recorder
