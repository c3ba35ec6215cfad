#pragma once

/// The recognizer's parameters (config/recognizer_<implementation>.json), parsed in one place.
/// The document's "fitter" object belongs to the implementation (its FitterFactory reads it).

#include <filesystem>
#include <string>

#include "apo/common/params.hpp"
#include "apo/recognizer/recognizer.hpp"

namespace apo::recognizer {

struct RecognizerParams {
  /// The object model library (deploy/models of the source tree by default).
  std::filesystem::path model_directory = default_model_directory();
  /// The workcell: the a priori world and which objects are fixed (deploy/workcells/paper.json
  /// of the source tree by default).
  std::filesystem::path workcell_file = default_workcell_file();
  RecognizerConfig config;
  /// Captures and world models kept per segment for replays and late duplicates.
  int max_segments = 256;

  static std::filesystem::path default_model_directory();
  static std::filesystem::path default_workcell_file();
};

/// Reads "model_directory", "workcell" (relative paths against `base_directory`, normally the
/// config file's folder), "max_segments", "difference" {k_sigma, min_change_m, opening_px,
/// closing_px, min_region_px, normal_radius_px}, "noise" {a_m, b_per_m, z0_m, baseline_m,
/// disparity_step_px} and "recognition" {min_score, min_inlier_ratio, min_visible_px,
/// min_vanished_fraction, settle_distance_m, settle_angle_rad, settle_score_tolerance} of
/// `reader`, and marks "fitter" as known. The caller reads "fitter"
/// and calls reader.finish().
/// @throws ParamError naming the source and the key: wrong type or value out of range.
RecognizerParams read_recognizer_params(ParamReader& reader,
                                        const std::filesystem::path& base_directory);

}  // namespace apo::recognizer
