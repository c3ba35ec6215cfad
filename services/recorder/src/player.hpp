#pragma once

// `apo bag play`: injects a recording into a running pipeline with the original timing (scaled
// by the rate), each channel through a raw writer with the QoS it was recorded with, or with
// --reliable through a reliable writer that waits for its reliable readers' acknowledgements.

#include <cstdint>
#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <string>

#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/recorder/reader.hpp"

namespace apo::recorder {

struct PlayOptions {
  double rate = 1.0;
  // Seconds into the recording to start at.
  double start_offset_s = 0.0;
  bool loop = false;
  // Recorded topics to play; nullopt = all.
  std::optional<std::set<std::string>> topics;
  // Recorded topic -> topic to publish on.
  std::map<std::string, std::string> remap;
  // Before playing, wait until the writer of every played topic (one with messages) has this
  // many matched readers...
  int wait_for_readers = 0;
  // ... at most this long (then fail); then 0.2 s more for the readers to match the writers.
  double wait_timeout_s = 10.0;
  // After playing, wait this long at most for reliable readers to acknowledge everything; with
  // `reliable`, also the longest one write waits for them.
  double ack_timeout_s = 10.0;
  // Every played channel's writer reliable, keep all, with a few unacknowledged samples at most
  // (paced_writer_qos): a write waits until the reliable readers acknowledged, so a reader that
  // keeps up loses nothing, and playback runs no faster than they read. Off (the default): the
  // QoS each channel was recorded with, so the pipeline's readers see what they saw live.
  bool reliable = false;
  // Draw a progress bar on `progress_out`.
  bool progress = false;
};

struct PlayReport {
  std::uint64_t published = 0;
  int passes = 0;  // complete passes through the recording
  bool interrupted = false;
  bool acknowledged = true;  // every reliable reader acknowledged everything in time
  // With `reliable`: set when a write waited ack_timeout_s in vain and play stopped there
  // (which topic, which message); nothing after it was published.
  std::optional<std::string> stalled;
};

// Plays `reader` through writers on `participant` (which must register only raw types: give
// it a participant of its own). Sleeps on `loop`, so Loop::stop() (StopOnSignals) interrupts.
// Notes go to `log`, the progress bar to `progress_out`.
// @throws std::runtime_error when readers do not show up in time or a channel cannot be played;
// McapError on a corrupt chunk.
PlayReport play(const McapReader& reader, dds::Participant& participant, const PlayOptions& options,
                dds::Loop& loop, std::ostream& log, std::ostream& progress_out);

}  // namespace apo::recorder
