#include "apo/recognizer/params.hpp"

#include <utility>

namespace apo::recognizer {
namespace {

void positive(ParamReader& r, std::string_view key, double value) {
  if (!(value > 0.0)) {
    r.fail(key, "must be positive");
  }
}

void non_negative(ParamReader& r, std::string_view key, double value) {
  if (!(value >= 0.0)) {
    r.fail(key, "must not be negative");
  }
}

void fraction(ParamReader& r, std::string_view key, double value) {
  if (!(value >= 0.0 && value <= 1.0)) {
    r.fail(key, "must be in [0, 1]");
  }
}

}  // namespace

std::filesystem::path RecognizerParams::default_model_directory() {
  return std::filesystem::path(APO_RECOGNIZER_DEPLOY_DIR) / "models";
}

std::filesystem::path RecognizerParams::default_workcell_file() {
  return std::filesystem::path(APO_RECOGNIZER_DEPLOY_DIR) / "workcells" / "paper.json";
}

RecognizerParams read_recognizer_params(ParamReader& reader,
                                        const std::filesystem::path& base_directory) {
  RecognizerParams params;
  const auto read_path = [&](std::string_view key, std::filesystem::path& out) {
    std::string text;
    if (reader.read(key, text)) {
      if (text.empty()) {
        reader.fail(key, "must not be empty");
      }
      const std::filesystem::path p(text);
      out = p.is_absolute() ? p : (base_directory / p).lexically_normal();
    }
  };
  read_path("model_directory", params.model_directory);
  read_path("workcell", params.workcell_file);
  if (reader.read("max_segments", params.max_segments) && params.max_segments < 2) {
    reader.fail("max_segments", "must be at least 2");
  }

  ParamReader d = reader.object("difference");
  DifferenceParams& dp = params.config.difference;
  if (d.read("k_sigma", dp.k_sigma)) {
    positive(d, "k_sigma", dp.k_sigma);
  }
  if (d.read("min_change_m", dp.min_change_m)) {
    non_negative(d, "min_change_m", dp.min_change_m);
  }
  for (const auto& [key, value] : {std::pair<std::string_view, int*>{"opening_px", &dp.opening_px},
                                   {"closing_px", &dp.closing_px}}) {
    if (d.read(key, *value) && (*value < 0 || *value > 10)) {
      d.fail(key, "must be in [0, 10]");
    }
  }
  if (d.read("min_region_px", dp.min_region_px) && dp.min_region_px < 1) {
    d.fail("min_region_px", "must be at least 1");
  }
  if (d.read("normal_radius_px", dp.normal_radius_px) &&
      (dp.normal_radius_px < 1 || dp.normal_radius_px > 10)) {
    d.fail("normal_radius_px", "must be in [1, 10]");
  }

  ParamReader n = reader.object("noise");
  DepthNoise& np = params.config.noise;
  if (n.read("a_m", np.a_m)) {
    positive(n, "a_m", np.a_m);
  }
  for (const auto& [key, value] : {std::pair<std::string_view, double*>{"b_per_m", &np.b_per_m},
                                   {"z0_m", &np.z0_m},
                                   {"baseline_m", &np.baseline_m},
                                   {"disparity_step_px", &np.disparity_step_px}}) {
    if (n.read(key, *value)) {
      non_negative(n, key, *value);
    }
  }

  ParamReader g = reader.object("recognition");
  RecognitionParams& rp = params.config.recognition;
  if (g.read("min_score", rp.min_score) && !(rp.min_score > -1.0 && rp.min_score <= 1.0)) {
    g.fail("min_score", "must be in (-1, 1]");
  }
  if (g.read("min_inlier_ratio", rp.min_inlier_ratio)) {
    fraction(g, "min_inlier_ratio", rp.min_inlier_ratio);
  }
  if (g.read("min_visible_px", rp.min_visible_px) && rp.min_visible_px < 1) {
    g.fail("min_visible_px", "must be at least 1");
  }
  if (g.read("min_vanished_fraction", rp.min_vanished_fraction)) {
    fraction(g, "min_vanished_fraction", rp.min_vanished_fraction);
  }
  if (g.read("settle_distance_m", rp.settle_distance_m)) {
    non_negative(g, "settle_distance_m", rp.settle_distance_m);
  }
  if (g.read("settle_angle_rad", rp.settle_angle_rad) &&
      !(rp.settle_angle_rad > 0.0 && rp.settle_angle_rad < 0.5)) {
    g.fail("settle_angle_rad", "must be in (0, 0.5)");
  }
  if (g.read("settle_score_tolerance", rp.settle_score_tolerance)) {
    non_negative(g, "settle_score_tolerance", rp.settle_score_tolerance);
  }
  reader.has("fitter");
  return params;
}

}  // namespace apo::recognizer
