#include "player.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "apo/recorder/playback.hpp"
#include "conversions.hpp"
#include "raw_type.hpp"

namespace apo::recorder {

using Clock = std::chrono::steady_clock;

namespace {

// How long play waits, once every writer has its readers, for the readers to match the writers.
constexpr auto kSettle = std::chrono::milliseconds(200);

std::chrono::nanoseconds seconds(double s) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(s));
}

class ProgressBar {
 public:
  ProgressBar(std::ostream& out, bool enabled, double total_s)
      : out_(out), enabled_(enabled), total_s_(total_s) {}

  void update(double at_s, std::uint64_t published, bool force = false) {
    const auto now = Clock::now();
    if (!enabled_ || (!force && now - last_ < std::chrono::milliseconds(100))) {
      return;
    }
    last_ = now;
    constexpr int kWidth = 30;
    const double fraction = total_s_ > 0 ? std::clamp(at_s / total_s_, 0.0, 1.0) : 1.0;
    const int filled = static_cast<int>(std::lround(fraction * kWidth));
    char line[128];
    std::snprintf(line, sizeof(line), "\r[%-*s] %7.1f / %.1f s  %llu msgs", kWidth,
                  std::string(static_cast<std::size_t>(filled), '#').c_str(), at_s, total_s_,
                  static_cast<unsigned long long>(published));
    out_ << line << std::flush;
    drawn_ = true;
  }
  void finish() {
    if (drawn_) {
      out_ << '\n' << std::flush;
    }
  }

 private:
  std::ostream& out_;
  bool enabled_;
  double total_s_;
  Clock::time_point last_{};
  bool drawn_ = false;
};

}  // namespace

PlayReport play(const McapReader& reader, dds::Participant& participant, const PlayOptions& options,
                dds::Loop& loop, std::ostream& log, std::ostream& progress_out) {
  const FileSummary& summary = reader.summary();
  PlayReport report;
  for (const auto& [from, to] : options.remap) {
    if (summary.channel(from) == nullptr) {
      log << "[warn] --remap " << from << ":=" << to << ": the recording has no topic " << from
          << "\n";
    }
  }

  // A writer per played channel, created before the first message so discovery has begun.
  std::map<std::string, eprosima::fastdds::dds::TypeSupport> types;
  std::map<std::uint16_t, std::unique_ptr<RawWriter>> writers;
  std::set<std::string> played_topics;
  for (const auto& [id, channel] : summary.channels) {
    if (options.topics && !options.topics->contains(channel.topic)) {
      continue;
    }
    // A topic without messages gets no writer (and is not waited for).
    const auto count = summary.statistics.channel_message_counts.find(id);
    if (count != summary.statistics.channel_message_counts.end() && count->second == 0) {
      continue;
    }
    const Schema* schema = summary.schema_of(channel);
    const std::string type = schema != nullptr ? schema->name : "";
    if (channel.message_encoding != "cdr" || type.empty()) {
      log << "[warn] " << channel.topic << " is not DDS data (encoding '"
          << channel.message_encoding << "', type '" << type << "'): not played\n";
      continue;
    }
    const auto keyed = channel.metadata.find("keyed");
    if (keyed != channel.metadata.end() && keyed->second == "true" &&
        generated_type(type) == nullptr) {
      log << "[warn] " << channel.topic << ": keyed type " << type
          << " is unknown to this program (no key can be computed): not played\n";
      continue;
    }
    const auto remapped = options.remap.find(channel.topic);
    const std::string topic = remapped != options.remap.end() ? remapped->second : channel.topic;
    auto [it, inserted] = types.try_emplace(type);
    if (inserted) {
      it->second = raw_type_support(type);
    }
    std::string qos_text;
    auto qos = replay_writer_qos(channel.metadata, &qos_text);
    if (options.reliable) {
      qos = paced_writer_qos(qos, options.ack_timeout_s, &qos_text);
    }
    writers[id] = std::make_unique<RawWriter>(participant, topic, it->second, qos);
    played_topics.insert(channel.topic);
    log << "[info] " << channel.topic << (topic != channel.topic ? " -> " + topic : "") << ": "
        << type << ", " << qos_text << "\n";
  }
  if (options.topics) {
    for (const std::string& t : *options.topics) {
      if (summary.channel(t) == nullptr) {
        log << "[warn] --topics " << t << ": not in the recording\n";
      }
    }
  }
  if (writers.empty()) {
    throw std::runtime_error("nothing to play");
  }

  if (options.wait_for_readers > 0) {
    const auto deadline = Clock::now() + seconds(options.wait_timeout_s);
    for (const auto& [id, w] : writers) {
      while (w->matched_readers() < options.wait_for_readers && !loop.stopped()) {
        if (Clock::now() >= deadline) {
          throw std::runtime_error(w->topic() + " has " + std::to_string(w->matched_readers()) +
                                   " readers after " + std::to_string(options.wait_timeout_s) +
                                   " s, fewer than --wait-for-readers " +
                                   std::to_string(options.wait_for_readers));
        }
        // Matching has no event to wait on here; poll like Writer::wait_for_readers.
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    // A writer sees its reader before the reader necessarily sees the writer, and a reader
    // drops samples of writers it has not matched yet (all of a best-effort one's, and the
    // overwritten ones of a keep-last one). DDS tells the writer nothing of that side, so the
    // readers get a moment to finish matching.
    loop.run_until([] { return false; }, kSettle);
  }

  ReadOptions selection;
  selection.topics = played_topics;
  selection.start_time =
      summary.statistics.message_start_time +
      static_cast<std::uint64_t>(std::llround(std::max(options.start_offset_s, 0.0) * 1e9));
  const PlaybackSchedule schedule(options.rate, selection.start_time);
  const double total_s =
      summary.statistics.message_end_time > selection.start_time
          ? static_cast<double>(summary.statistics.message_end_time - selection.start_time) * 1e-9
          : 0.0;
  ProgressBar bar(progress_out, options.progress, total_s);
  RawSample sample;
  while (!loop.stopped()) {
    const auto start = Clock::now();
    reader.read_messages(selection, [&](const MessageView& m) {
      const auto due = start + schedule.due(m.header.log_time);
      if (Clock::now() < due) {
        loop.run_until([] { return false; }, due - Clock::now());
      }
      if (loop.stopped()) {
        return false;
      }
      sample.bytes.assign(m.data.begin(), m.data.end());
      RawWriter& writer = *writers.at(m.channel.id);
      // Only a paced writer blocks. A write that fails before its time is up did not add the
      // sample (Fast DDS can give up early when acknowledgements arrive as it waits): retry.
      const auto write_deadline = Clock::now() + seconds(options.ack_timeout_s);
      bool written = writer.write(sample);
      while (!written && Clock::now() < write_deadline && !loop.stopped()) {
        written = writer.write(sample);
      }
      if (!written && loop.stopped()) {
        return false;
      }
      if (!written) {
        // Its reliable readers did not acknowledge within the bound. Stop rather than drop the
        // sample and wait as long again for each of the next ones.
        char text[320];
        std::snprintf(
            text, sizeof(text),
            ": a write waited %g s (--ack-timeout) for the reliable readers to acknowledge; "
            "stopped at message %u of the topic, %.3f s into the recording, after %llu messages",
            options.ack_timeout_s, m.header.sequence,
            static_cast<double>(m.header.log_time - schedule.first_log_time()) * 1e-9,
            static_cast<unsigned long long>(report.published));
        report.stalled = writer.topic() + text;
        return false;
      }
      ++report.published;
      bar.update(static_cast<double>(m.header.log_time - schedule.first_log_time()) * 1e-9,
                 report.published);
      return true;
    });
    if (loop.stopped() || report.stalled) {
      break;
    }
    ++report.passes;
    bar.update(total_s, report.published, true);
    if (!options.loop) {
      break;
    }
  }
  bar.finish();
  report.interrupted = loop.stopped();
  if (report.stalled) {
    report.acknowledged = false;
    return report;  // the readers that stalled it would only stall the wait below as well
  }

  // Reliable readers get everything before the writers go (with them, their history).
  const auto deadline = Clock::now() + seconds(options.ack_timeout_s);
  for (const auto& [id, w] : writers) {
    if (!w->reliable() || w->matched_readers() == 0) {
      continue;
    }
    const auto left = std::max(deadline - Clock::now(), Clock::duration::zero());
    if (!w->wait_for_acknowledgments(std::chrono::duration_cast<std::chrono::milliseconds>(left))) {
      log << "[warn] " << w->topic() << ": not every reader acknowledged within "
          << options.ack_timeout_s << " s\n";
      report.acknowledged = false;
    }
  }
  return report;
}

}  // namespace apo::recorder
