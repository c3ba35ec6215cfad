#pragma once

/// The scenario's clock across restarts of apo-sensor-sim. Frame k is stamped start_ns + k /
/// frame_rate_hz (simulated seconds) and is due at wall time start_ns + k / (frame_rate_hz *
/// time_scale). A restarted simulator that finds the clock of its run in its state file goes on
/// with the frame due now, so the person's demonstration goes on where it was (the segmenter sees
/// a gap), instead of starting the scenario again.

#include <cstdint>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

namespace apo::sensor_sim {

struct ScenarioClock {
  std::string scenario;
  double frame_rate_hz = 30.0;
  double time_scale = 1.0;
  std::uint64_t seed = 1;
  /// Wall time [ns] of frame 0, also the stamp origin.
  std::uint64_t start_ns = 0;

  /// True if `other` is the clock of a simulator playing the same scenario the same way (the
  /// start aside): only then may a restarted simulator go on with it.
  bool same_play(const ScenarioClock& other) const;
  /// The first frame not yet due at wall time `now_ns` (0 before start_ns).
  std::uint64_t frame_due(std::uint64_t now_ns) const;
  /// The simulated time [s] a capture requested with stamp `stamp_ns` shows: the stamp's time
  /// on the clock, clamped to [0, latest_s] (latest_s: the time of the latest published frame);
  /// latest_s for a stamp at or before start_ns (0: none).
  /// The same request thus gives the same image, even when a restarted simulator answers it again.
  double capture_time_s(std::uint64_t stamp_ns, double latest_s) const;
};

/// {"format": "apo-sensor-sim/1", "scenario", "frame_rate_hz", "time_scale", "seed", "start_ns"}
nlohmann::json clock_to_json(const ScenarioClock& clock);
/// @throws std::invalid_argument naming what is missing or wrong.
ScenarioClock clock_from_json(const nlohmann::json& j);

}  // namespace apo::sensor_sim
