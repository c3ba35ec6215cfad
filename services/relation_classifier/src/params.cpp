#include "apo/relation_classifier/params.hpp"

#include <cmath>

namespace apo::relation_classifier {
namespace {

constexpr double kMaxContactAngleRad = 0.5;
constexpr double kMaxClassifierAngleRad = 15.0 * 3.14159265358979323846 / 180.0;

void require_positive(ParamReader& r, std::string_view key, double value) {
  if (!(value > 0.0)) {
    r.fail(key, "must be positive");
  }
}

}  // namespace

std::filesystem::path RelationClassifierParams::default_model_directory() {
  return std::filesystem::path(APO_RELATION_CLASSIFIER_DEPLOY_DIR) / "models";
}

std::filesystem::path RelationClassifierParams::default_workcell_file() {
  return std::filesystem::path(APO_RELATION_CLASSIFIER_DEPLOY_DIR) / "workcells" / "paper.json";
}

void read_identification_params(ParamReader& reader, IdentificationParams& params) {
  ParamReader contacts = reader.object("contacts");
  ContactParams& c = params.contacts;
  if (contacts.read("distance_tolerance_m", c.distance_tolerance_m)) {
    require_positive(contacts, "distance_tolerance_m", c.distance_tolerance_m);
  }
  if (contacts.read("angle_tolerance_rad", c.angle_tolerance_rad) &&
      !(c.angle_tolerance_rad > 0.0 && c.angle_tolerance_rad < kMaxContactAngleRad)) {
    contacts.fail("angle_tolerance_rad", "must be in (0, 0.5)");
  }
  if (contacts.read("min_overlap_area_m2", c.min_overlap_area_m2) &&
      !(c.min_overlap_area_m2 >= 0.0)) {
    contacts.fail("min_overlap_area_m2", "must not be negative");
  }

  ParamReader classifier = reader.object("classifier");
  double& a = params.classifier.angle_tolerance_rad;
  if (classifier.read("angle_tolerance_rad", a) && !(a > 0.0 && a <= kMaxClassifierAngleRad)) {
    classifier.fail("angle_tolerance_rad", "must be in (0, 15 deg]");
  }

  ParamReader path = reader.object("path");
  PathParams& p = params.path;
  for (const auto& [key, value] :
       {std::pair<std::string_view, double*>{"detach_distance_m", &p.detach_distance_m},
        {"lateral_margin_m", &p.lateral_margin_m},
        {"max_lateral_travel_m", &p.max_lateral_travel_m}}) {
    if (path.read(key, *value)) {
      require_positive(path, key, *value);
    }
  }
  if (path.read("max_steps", p.max_steps) && p.max_steps < 1) {
    path.fail("max_steps", "must be at least 1");
  }
}

void read_correction_params(ParamReader& reader, FineLocalizationParams& params) {
  ParamReader r = reader.object("correction");
  r.read("enabled", params.enabled);
  for (const auto& [key, value] :
       {std::pair<std::string_view, double*>{"observation_sigma_m", &params.observation_sigma_m},
        {"observation_sigma_rad", &params.observation_sigma_rad},
        {"constraint_sigma_m", &params.constraint_sigma_m},
        {"constraint_sigma_rad", &params.constraint_sigma_rad},
        {"pair_angle_rad", &params.pair_angle_rad},
        {"residual_tolerance_m", &params.residual_tolerance_m},
        {"residual_tolerance_rad", &params.residual_tolerance_rad},
        {"penetration_tolerance_m", &params.penetration_tolerance_m},
        {"max_correction_m", &params.max_correction_m},
        {"max_correction_rad", &params.max_correction_rad},
        {"repair_distance_m", &params.repair_distance_m},
        {"repair_angle_rad", &params.repair_angle_rad},
        {"snap_chi2", &params.snap_chi2}}) {
    if (r.read(key, *value)) {
      require_positive(r, key, *value);
    }
  }
  if (r.read("max_iterations", params.max_iterations) && params.max_iterations < 1) {
    r.fail("max_iterations", "must be at least 1");
  }
  if (r.read("max_repair_changes", params.max_repair_changes) &&
      !(params.max_repair_changes >= 0 && params.max_repair_changes <= 3)) {
    r.fail("max_repair_changes", "must be in [0, 3]");
  }
  if (!(params.pair_angle_rad < kMaxContactAngleRad)) {
    r.fail("pair_angle_rad", "must be below 0.5");
  }
}

RelationClassifierParams params_from_json(const nlohmann::json& json, const std::string& source,
                                          const std::filesystem::path& base_directory) {
  RelationClassifierParams params;
  ParamReader reader(json, source);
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
  read_identification_params(reader, params.identification);
  read_correction_params(reader, params.correction);
  reader.finish();
  return params;
}

}  // namespace apo::relation_classifier
