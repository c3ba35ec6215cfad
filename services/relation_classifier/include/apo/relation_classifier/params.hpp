#pragma once

/// The relation classifier's parameters (config/relation_classifier.json), parsed in one place.

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "apo/common/params.hpp"
#include "apo/relation_classifier/fine_localization.hpp"
#include "apo/relation_classifier/identification.hpp"

namespace apo::relation_classifier {

struct RelationClassifierParams {
  /// The object model library (deploy/models of the source tree by default).
  std::filesystem::path model_directory = default_model_directory();
  /// The workcell: a priori start places and the warehouse table (deploy/workcells/paper.json of
  /// the source tree by default).
  std::filesystem::path workcell_file = default_workcell_file();
  IdentificationParams identification;
  FineLocalizationParams correction;

  static std::filesystem::path default_model_directory();
  static std::filesystem::path default_workcell_file();
};

/// Reads the keys "contacts" {distance_tolerance_m, angle_tolerance_rad, min_overlap_area_m2},
/// "classifier" {angle_tolerance_rad} and "path" {detach_distance_m, lateral_margin_m,
/// max_lateral_travel_m, max_steps} of `reader` into `params`; missing keys keep their values.
/// @throws ParamError on wrong types, unknown keys inside these objects, or values out of range.
void read_identification_params(ParamReader& reader, IdentificationParams& params);

/// Reads the keys of "correction" (fine localization and repair: enabled, observation_sigma_m,
/// observation_sigma_rad, constraint_sigma_m, constraint_sigma_rad, max_iterations,
/// pair_angle_rad, residual_tolerance_m, residual_tolerance_rad, penetration_tolerance_m,
/// max_correction_m, max_correction_rad, repair_distance_m, repair_angle_rad,
/// max_repair_changes, snap_chi2) of `reader` into `params`; missing keys keep their values.
/// @throws ParamError on wrong types, unknown keys, or values out of range.
void read_correction_params(ParamReader& reader, FineLocalizationParams& params);

/// Parses a whole config document: the keys above plus "model_directory" and "workcell"
/// (relative paths are resolved against `base_directory`, normally the config file's folder).
/// @throws ParamError naming `source` and the key.
RelationClassifierParams params_from_json(const nlohmann::json& json, const std::string& source,
                                          const std::filesystem::path& base_directory);

}  // namespace apo::relation_classifier
