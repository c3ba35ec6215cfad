#pragma once

/// The timing and topic mapping of `apo bag play`, without DDS.

#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>

namespace apo::recorder {

/// Parses "FROM:=TO" into remap[FROM] = TO.
/// @throws std::invalid_argument on anything else or a repeated FROM.
void parse_remap(std::string_view text, std::map<std::string, std::string>& remap);

/// When each message is due, relative to the start of playback: the recorded spacing of log
/// times divided by the rate.
class PlaybackSchedule {
 public:
  /// `first_log_time` is played at offset 0. @throws std::invalid_argument unless rate > 0.
  PlaybackSchedule(double rate, std::uint64_t first_log_time);

  /// 0 for messages logged before first_log_time.
  std::chrono::nanoseconds due(std::uint64_t log_time) const;

  double rate() const { return rate_; }
  std::uint64_t first_log_time() const { return first_; }

 private:
  double rate_;
  std::uint64_t first_;
};

}  // namespace apo::recorder
