#pragma once

/// apo-sensor-sim's parameters (config/sensor_sim.json), parsed in one place.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/common/params.hpp"
#include "apo/sensor_sim/brightness_renderer.hpp"
#include "apo/sensor_sim/range_renderer.hpp"

namespace apo::sensor_sim {

struct SensorSimParams {
  /// The scenario to play (deploy/scenarios/paper.json of the source tree by default).
  std::filesystem::path scenario_file = default_scenario_file();
  double frame_rate_hz = 30.0;
  /// Simulated seconds per wall-clock second: 1 plays in real time, 10 ten times faster (frames
  /// are then published at 10 x frame_rate_hz, their stamps in simulated time).
  double time_scale = 1.0;
  /// Seed of the camera noise; range captures use seed ^ capture id.
  std::uint64_t seed = 1;
  /// How many times the scenario's loop is played (1 to kMaxRepeat; more than 1 needs a cyclic
  /// scenario, see README "Repeating a scenario").
  int repeat = 1;
  static constexpr int kMaxRepeat = 100000;
  /// Where to write the ground truth at start-up (empty: nowhere).
  std::filesystem::path ground_truth_file;
  LightingParams lighting;
  NoiseParams range_noise;

  static std::filesystem::path default_scenario_file();
};

/// Reads the lighting keys (light_direction_W, ambient, exposure, noise_sigma, drift_amplitude,
/// drift_period_s, flicker_amplitude, flicker_frequency_hz, gain_jitter, background).
/// @throws ParamError on wrong types or values out of range.
void read_lighting_params(ParamReader& reader, LightingParams& lighting);

/// Reads the range noise keys (the fields of NoiseParams by name).
/// @throws ParamError on wrong types or values out of range.
void read_noise_params(ParamReader& reader, NoiseParams& noise);

/// Parses a config document: "scenario", "frame_rate_hz", "time_scale", "seed", "repeat",
/// "ground_truth_file", "lighting" {...}, "range_noise" {...}. Relative paths are resolved against
/// `base_directory` (normally the config file's folder).
/// @throws ParamError naming `source` and the key.
SensorSimParams params_from_json(const nlohmann::json& json, const std::string& source,
                                 const std::filesystem::path& base_directory);

/// Removes `--name VALUE` from argv (which stays null-terminated, argc updated) and returns VALUE,
/// or nullopt if absent: for options of one service that service_main does not know.
/// @throws std::invalid_argument if `--name` is the last argument.
std::optional<std::string> take_option(int& argc, char** argv, std::string_view name);

}  // namespace apo::sensor_sim
