#include "apo/planner/params.hpp"

#include "apo/common/params.hpp"

namespace apo::planner {
namespace {

void read_non_negative(ParamReader& reader, std::string_view key, double& value) {
  reader.read(key, value);
  if (value < 0.0) {
    reader.fail(key, "must be >= 0");
  }
}

void read_positive(ParamReader& reader, std::string_view key, double& value) {
  reader.read(key, value);
  if (value <= 0.0) {
    reader.fail(key, "must be > 0");
  }
}

}  // namespace

PlannerParams read_planner_params(ParamReader& reader) {
  PlannerParams p;
  read_non_negative(reader, "approach_offset_m", p.approach_offset_m);
  read_non_negative(reader, "start_offset_m", p.start_offset_m);
  read_non_negative(reader, "overtravel_m", p.overtravel_m);
  if (reader.has("transport_height_m")) {
    double height = 0.0;
    reader.require("transport_height_m", height);
    p.transport_height_m = height;
  }
  read_non_negative(reader, "collision_margin_m", p.collision_margin_m);
  read_non_negative(reader, "grasp_approach_m", p.grasp_approach_m);
  read_positive(reader, "sample_step_m", p.sample_step_m);
  read_positive(reader, "sample_step_rad", p.sample_step_rad);
  read_positive(reader, "contact_distance_m", p.contact_distance_m);
  read_positive(reader, "contact_angle_rad", p.contact_angle_rad);
  read_positive(reader, "contact_min_area_m2", p.contact_min_area_m2);
  return p;
}

PlannerParams planner_params_from_json(const nlohmann::json& j, const std::string& source) {
  ParamReader reader(j, source);
  PlannerParams p = read_planner_params(reader);
  reader.finish();
  return p;
}

nlohmann::json planner_params_to_json(const PlannerParams& p) {
  nlohmann::json j = {
      {"approach_offset_m", p.approach_offset_m}, {"start_offset_m", p.start_offset_m},
      {"overtravel_m", p.overtravel_m},           {"collision_margin_m", p.collision_margin_m},
      {"grasp_approach_m", p.grasp_approach_m},   {"sample_step_m", p.sample_step_m},
      {"sample_step_rad", p.sample_step_rad},     {"contact_distance_m", p.contact_distance_m},
      {"contact_angle_rad", p.contact_angle_rad}, {"contact_min_area_m2", p.contact_min_area_m2},
  };
  if (p.transport_height_m) {
    j["transport_height_m"] = *p.transport_height_m;
  }
  return j;
}

std::filesystem::path PlannerConfig::default_model_directory() {
  return std::filesystem::path(APO_PLANNER_DEPLOY_DIR) / "models";
}

std::filesystem::path PlannerConfig::default_workcell_file() {
  return std::filesystem::path(APO_PLANNER_DEPLOY_DIR) / "workcells" / "paper.json";
}

PlannerConfig planner_config_from_json(const nlohmann::json& j, const std::string& source,
                                       const std::filesystem::path& base_directory) {
  PlannerConfig config;
  ParamReader reader(j, source);
  const auto read_path = [&](std::string_view key, std::filesystem::path& path) {
    std::string text;
    if (reader.read(key, text)) {
      if (text.empty()) {
        reader.fail(key, "must not be empty");
      }
      path = std::filesystem::path(text);
      if (path.is_relative()) {
        path = base_directory / path;
      }
      path = path.lexically_normal();
    }
  };
  read_path("model_directory", config.model_directory);
  read_path("workcell", config.workcell_file);
  read_non_negative(reader, "pre_world_timeout_s", config.pre_world_timeout_s);
  ParamReader planner = reader.object("planner");
  config.planner = read_planner_params(planner);
  reader.finish();
  return config;
}

}  // namespace apo::planner
