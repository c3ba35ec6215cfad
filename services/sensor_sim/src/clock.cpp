#include "apo/sensor_sim/clock.hpp"

#include <algorithm>
#include <stdexcept>

namespace apo::sensor_sim {

bool ScenarioClock::same_play(const ScenarioClock& o) const {
  return scenario == o.scenario && frame_rate_hz == o.frame_rate_hz && time_scale == o.time_scale &&
         seed == o.seed && repeat == o.repeat;
}

double ScenarioClock::capture_time_s(std::uint64_t stamp_ns, double latest_s) const {
  if (stamp_ns <= start_ns) {
    return std::max(latest_s, 0.0);  // no stamp of this clock: the latest frame's time
  }
  const double t = static_cast<double>(stamp_ns - start_ns) * 1e-9;
  return std::clamp(t, 0.0, std::max(latest_s, 0.0));
}

nlohmann::json clock_to_json(const ScenarioClock& c) {
  return {{"format", "apo-sensor-sim/1"},
          {"scenario", c.scenario},
          {"frame_rate_hz", c.frame_rate_hz},
          {"time_scale", c.time_scale},
          {"seed", c.seed},
          {"repeat", c.repeat},
          {"start_ns", c.start_ns},
          {"next_frame", c.next_frame}};
}

ScenarioClock clock_from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "apo-sensor-sim/1") {
    throw std::invalid_argument("not a sensor-sim state (format apo-sensor-sim/1)");
  }
  const auto need = [&](const char* key, bool ok) {
    if (!j.contains(key) || !ok) {
      throw std::invalid_argument(std::string("sensor-sim state: '") + key +
                                  "' is missing or of the wrong type");
    }
  };
  ScenarioClock c;
  need("scenario", j.contains("scenario") && j["scenario"].is_string());
  need("frame_rate_hz", j.contains("frame_rate_hz") && j["frame_rate_hz"].is_number());
  need("time_scale", j.contains("time_scale") && j["time_scale"].is_number());
  need("seed", j.contains("seed") && j["seed"].is_number_unsigned());
  need("start_ns", j.contains("start_ns") && j["start_ns"].is_number_unsigned());
  need("next_frame", j.contains("next_frame") && j["next_frame"].is_number_unsigned());
  c.scenario = j["scenario"];
  c.frame_rate_hz = j["frame_rate_hz"];
  c.time_scale = j["time_scale"];
  c.seed = j["seed"];
  c.start_ns = j["start_ns"];
  c.next_frame = j["next_frame"];
  if (j.contains("repeat")) {
    need("repeat", j["repeat"].is_number_integer() && j["repeat"].get<std::int64_t>() >= 1 &&
                       j["repeat"].get<std::int64_t>() <= 1000000);
    c.repeat = static_cast<int>(j["repeat"].get<std::int64_t>());
  }
  if (!(c.frame_rate_hz > 0.0) || !(c.time_scale > 0.0)) {
    throw std::invalid_argument("sensor-sim state: frame_rate_hz and time_scale must be positive");
  }
  return c;
}

}  // namespace apo::sensor_sim
