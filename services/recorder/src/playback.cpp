#include "apo/recorder/playback.hpp"

#include <cmath>
#include <stdexcept>

namespace apo::recorder {

void parse_remap(std::string_view text, std::map<std::string, std::string>& remap) {
  const std::size_t at = text.find(":=");
  if (at == std::string_view::npos || at == 0 || at + 2 == text.size()) {
    throw std::invalid_argument("--remap '" + std::string(text) + "': expected FROM:=TO");
  }
  const std::string from(text.substr(0, at));
  if (!remap.emplace(from, std::string(text.substr(at + 2))).second) {
    throw std::invalid_argument("--remap: " + from + " is remapped twice");
  }
}

PlaybackSchedule::PlaybackSchedule(double rate, std::uint64_t first_log_time)
    : rate_(rate), first_(first_log_time) {
  if (!(rate > 0.0) || !std::isfinite(rate)) {
    throw std::invalid_argument("the playback rate must be a positive number");
  }
}

std::chrono::nanoseconds PlaybackSchedule::due(std::uint64_t log_time) const {
  if (log_time <= first_) {
    return std::chrono::nanoseconds(0);
  }
  return std::chrono::nanoseconds(
      static_cast<std::int64_t>(std::llround(static_cast<double>(log_time - first_) / rate_)));
}

}  // namespace apo::recorder
