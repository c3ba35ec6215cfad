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
  reader.finish();
  return params;
}

}  // namespace apo::relation_classifier
