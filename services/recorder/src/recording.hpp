#pragma once

// The recording engine shared by `apo bag record` and the apo-recorder service: a participant of
// its own with a raw reader per topic, and one thread that owns the MCAP writer. It takes every
// sample as it arrived on the wire and writes it with its receive time (log time) and source
// timestamp (publish time); chunks are written when full or chunk_duration_s after their first
// message, so a crash loses at most that much; files are split by size or age.

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/core/condition/GuardCondition.hpp>

#include "apo/dds/participant.hpp"
#include "apo/recorder/params.hpp"
#include "apo/recorder/writer.hpp"
#include "conversions.hpp"
#include "raw_type.hpp"

namespace apo::recorder {

struct RecordingOptions {
  // Pipeline topics to record; empty = all.
  std::vector<std::string> topics;
  // The first file when set (later ones: split_path(output, n)); otherwise each file is named
  // recording_path(directory, prefix, its start time).
  std::filesystem::path output;
  std::filesystem::path directory;
  std::string prefix = "apo";
  WriterOptions mcap;
  double chunk_duration_s = 1.0;
  std::uint64_t split_size_bytes = 0;
  double split_duration_s = 0.0;
  // Stop after this many messages; 0 = no limit.
  std::uint64_t max_messages = 0;
};

// The options of the service's config (output_directory resolved by the caller).
RecordingOptions recording_options(const RecorderParams& params,
                                   const std::filesystem::path& directory);

// @throws std::invalid_argument naming an unknown topic.
std::vector<TopicSpec> resolve_topics(const std::vector<std::string>& names);

class Recorder {
 public:
  // Creates the participant and the readers, opens the first file and starts recording.
  // `health` (optional) counts received samples and records errors; `on_finished` runs (on the
  // recording thread) when max_messages is reached.
  // @throws on a bad topic or when the participant or the first file cannot be created.
  Recorder(const dds::DdsOptions& dds, const std::string& participant_name,
           RecordingOptions options, dds::Health* health = nullptr,
           std::function<void()> on_finished = {});
  // Stops, writes what is pending and closes the file.
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;
  Recorder(Recorder&&) = delete;
  Recorder& operator=(Recorder&&) = delete;

  // Stops recording and closes the file (idempotent).
  void stop();

  std::uint64_t messages() const { return messages_.load(); }
  std::vector<std::filesystem::path> files() const;
  // Writers matched by the reader of `topic` (for tools and tests).
  int matched_writers(const std::string& topic) const;

 private:
  struct Channel {
    TopicSpec topic;
    std::unique_ptr<RawReader> reader;
    std::uint16_t channel_id = 0;
    std::uint32_t sequence = 0;
  };

  void run();
  void drain(Channel& channel);
  void open_file();
  void close_file();
  void fail(const std::string& what);

  RecordingOptions options_;
  dds::Health* health_;
  std::function<void()> on_finished_;
  std::unique_ptr<dds::Participant> participant_;
  std::map<std::string, eprosima::fastdds::dds::TypeSupport> types_;
  std::vector<Channel> channels_;

  // Owned by the recording thread once it runs.
  std::unique_ptr<McapWriter> writer_;
  RawSample sample_;
  std::chrono::steady_clock::time_point chunk_deadline_;
  std::chrono::steady_clock::time_point file_started_;
  std::chrono::steady_clock::time_point retry_at_;
  int file_index_ = 0;
  std::string last_error_;

  mutable std::mutex files_mutex_;
  std::vector<std::filesystem::path> files_;
  std::atomic<std::uint64_t> messages_{0};
  std::atomic<bool> stop_{false};
  eprosima::fastdds::dds::GuardCondition stop_guard_;
  std::thread thread_;
};

}  // namespace apo::recorder
