#pragma once

/// The scenario's clock across restarts of apo-sensor-sim. Frame k is stamped start_ns + k /
/// frame_rate_hz (simulated seconds). The simulator saves its clock with the next frame to publish
/// every few frames; a restarted simulator that finds the clock of its play goes on from that
/// frame once a reader of its frames has matched again: simulated time stands still while the
/// sensor is down (the person waits for the camera), so no task is cut by the outage. Frames it
/// publishes again (at most the few since the last save) are the same frames, which the segmenter
/// ignores by their index.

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
  /// How many times the scenario's loop is played (a state without it: 1).
  int repeat = 1;
  /// Wall time [ns] of frame 0, also the stamp origin.
  std::uint64_t start_ns = 0;
  /// The next frame to publish.
  std::uint64_t next_frame = 0;

  /// True if `other` is the clock of a simulator playing the same scenario the same way (the
  /// start aside): only then may a restarted simulator go on with it.
  bool same_play(const ScenarioClock& other) const;
  /// The simulated time [s] a capture requested with stamp `stamp_ns` shows: the stamp's time
  /// on the clock, clamped to [0, latest_s] (latest_s: the time of the latest published frame);
  /// latest_s for a stamp at or before start_ns (0: none).
  /// The same request thus gives the same image, even when a restarted simulator answers it again.
  double capture_time_s(std::uint64_t stamp_ns, double latest_s) const;
};

/// {"format": "apo-sensor-sim/1", "scenario", "frame_rate_hz", "time_scale", "seed", "repeat",
///  "start_ns", "next_frame"}
nlohmann::json clock_to_json(const ScenarioClock& clock);
/// @throws std::invalid_argument naming what is missing or wrong.
ScenarioClock clock_from_json(const nlohmann::json& j);

}  // namespace apo::sensor_sim
