#include "apo/sensor_sim/params.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "apo/sensor_sim/scenario.hpp"

namespace apo::sensor_sim {
namespace {

constexpr double kHalfPi = 1.5707963267948966;

void require_non_negative(ParamReader& r, std::string_view key, double value) {
  if (!(value >= 0.0)) {
    r.fail(key, "must not be negative");
  }
}

void require_positive(ParamReader& r, std::string_view key, double value) {
  if (!(value > 0.0)) {
    r.fail(key, "must be positive");
  }
}

}  // namespace

std::filesystem::path SensorSimParams::default_scenario_file() {
  return default_scenario_directory() / "paper.json";
}

void read_lighting_params(ParamReader& r, LightingParams& l) {
  if (r.read("light_direction_W", l.light_direction_W) && !(l.light_direction_W.norm() > 0.0)) {
    r.fail("light_direction_W", "must not be zero");
  }
  if (r.read("ambient", l.ambient) && !(l.ambient >= 0.0 && l.ambient <= 1.0)) {
    r.fail("ambient", "must be in [0, 1]");
  }
  if (r.read("exposure", l.exposure)) {
    require_positive(r, "exposure", l.exposure);
  }
  for (const auto& [key, value] :
       {std::pair<std::string_view, double*>{"noise_sigma", &l.noise_sigma},
        {"drift_amplitude", &l.drift_amplitude},
        {"drift_period_s", &l.drift_period_s},
        {"flicker_amplitude", &l.flicker_amplitude},
        {"flicker_frequency_hz", &l.flicker_frequency_hz},
        {"gain_jitter", &l.gain_jitter}}) {
    if (r.read(key, *value)) {
      require_non_negative(r, key, *value);
    }
  }
  if (l.drift_amplitude + l.flicker_amplitude >= 1.0) {
    r.fail("drift_amplitude and flicker_amplitude together must stay below 1");
  }
  if (r.read("background", l.background) && !(l.background >= 0.0 && l.background <= 1.0)) {
    r.fail("background", "must be in [0, 1]");
  }
}

void read_noise_params(ParamReader& r, NoiseParams& n) {
  for (const auto& [key, value] : {std::pair<std::string_view, double*>{"axial_a_m", &n.axial_a_m},
                                   {"axial_b_per_m", &n.axial_b_per_m},
                                   {"axial_z0_m", &n.axial_z0_m},
                                   {"axial_grazing_m", &n.axial_grazing_m},
                                   {"lateral_a_px", &n.lateral_a_px},
                                   {"lateral_b_px", &n.lateral_b_px},
                                   {"baseline_m", &n.baseline_m},
                                   {"disparity_step_px", &n.disparity_step_px},
                                   {"edge_jump_m", &n.edge_jump_m}}) {
    if (r.read(key, *value)) {
      require_non_negative(r, key, *value);
    }
  }
  if (r.read("max_incidence_rad", n.max_incidence_rad) &&
      !(n.max_incidence_rad > 0.0 && n.max_incidence_rad <= kHalfPi)) {
    r.fail("max_incidence_rad", "must be in (0, pi/2]");
  }
  if (r.read("edge_band_px", n.edge_band_px) && n.edge_band_px < 0) {
    r.fail("edge_band_px", "must not be negative");
  }
  if (r.read("dropout_probability", n.dropout_probability) &&
      !(n.dropout_probability >= 0.0 && n.dropout_probability < 1.0)) {
    r.fail("dropout_probability", "must be in [0, 1)");
  }
}

SensorSimParams params_from_json(const nlohmann::json& json, const std::string& source,
                                 const std::filesystem::path& base_directory) {
  SensorSimParams p;
  ParamReader r(json, source);
  const auto read_path = [&](std::string_view key, std::filesystem::path& out, bool allow_empty) {
    std::string text;
    if (r.read(key, text)) {
      if (text.empty()) {
        if (!allow_empty) {
          r.fail(key, "must not be empty");
        }
        out.clear();
        return;
      }
      const std::filesystem::path path(text);
      out = path.is_absolute() ? path : (base_directory / path).lexically_normal();
    }
  };
  read_path("scenario", p.scenario_file, false);
  read_path("ground_truth_file", p.ground_truth_file, true);
  if (r.read("frame_rate_hz", p.frame_rate_hz) &&
      !(p.frame_rate_hz > 0.0 && p.frame_rate_hz <= 1000.0)) {
    r.fail("frame_rate_hz", "must be in (0, 1000]");
  }
  if (r.read("time_scale", p.time_scale) && !(p.time_scale > 0.0 && p.time_scale <= 1000.0)) {
    r.fail("time_scale", "must be in (0, 1000]");
  }
  r.read("seed", p.seed);
  if (r.read("repeat", p.repeat) && !(p.repeat >= 1 && p.repeat <= SensorSimParams::kMaxRepeat)) {
    r.fail("repeat", "must be from 1 to " + std::to_string(SensorSimParams::kMaxRepeat));
  }
  ParamReader lighting = r.object("lighting");
  read_lighting_params(lighting, p.lighting);
  ParamReader noise = r.object("range_noise");
  read_noise_params(noise, p.range_noise);
  r.finish();
  return p;
}

std::optional<std::string> take_option(int& argc, char** argv, std::string_view name) {
  for (int i = 1; i < argc; ++i) {
    if (argv[i] != name) {
      continue;
    }
    if (i + 1 >= argc) {
      throw std::invalid_argument(std::string(name) + " needs a value");
    }
    std::string value = argv[i + 1];
    for (int j = i; j + 2 <= argc; ++j) {
      argv[j] = argv[j + 2];
    }
    argc -= 2;
    return value;
  }
  return std::nullopt;
}

}  // namespace apo::sensor_sim
