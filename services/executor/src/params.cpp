#include "apo/executor/params.hpp"

#include <string_view>
#include <utility>

#include "apo/common/params.hpp"
#include "apo/relation_classifier/params.hpp"

namespace apo::executor {
namespace {

constexpr double kMaxTimeStep = 0.02;

void require_positive(ParamReader& r, std::string_view key, double value) {
  if (!(value > 0.0)) {
    r.fail(key, "must be positive");
  }
}

void require_non_negative(ParamReader& r, std::string_view key, double value) {
  if (!(value >= 0.0)) {
    r.fail(key, "must not be negative");
  }
}

}  // namespace

std::filesystem::path ExecutorConfig::default_model_directory() {
  return std::filesystem::path(APO_EXECUTOR_DEPLOY_DIR) / "models";
}

std::filesystem::path ExecutorConfig::default_workcell_file() {
  return std::filesystem::path(APO_EXECUTOR_DEPLOY_DIR) / "workcells" / "paper.json";
}

void read_executor_params(ParamReader& r, ExecutorParams& p) {
  if (r.read("time_step_s", p.time_step_s) &&
      !(p.time_step_s > 0.0 && p.time_step_s <= kMaxTimeStep)) {
    r.fail("time_step_s", "must be in (0, 0.02]");
  }
  if (r.read("solver_iterations", p.solver_iterations) && p.solver_iterations < 1) {
    r.fail("solver_iterations", "must be at least 1");
  }
  const std::pair<std::string_view, double*> positive[] = {
      {"collision_margin_m", &p.collision_margin_m},
      {"move_speed_m_s", &p.move_speed_m_s},
      {"guarded_speed_m_s", &p.guarded_speed_m_s},
      {"rotation_speed_rad_s", &p.rotation_speed_rad_s},
      {"contact_distance_m", &p.contact_distance_m},
      {"contact_match_angle_rad", &p.contact_match_angle_rad},
      {"collision_force_n", &p.collision_force_n},
      {"collision_depth_m", &p.collision_depth_m},
      {"jam_lag_m", &p.jam_lag_m},
      {"jam_angle_rad", &p.jam_angle_rad},
      {"release_tolerance_m", &p.release_tolerance_m},
      {"release_tolerance_rad", &p.release_tolerance_rad},
      {"chain_tolerance_m", &p.chain_tolerance_m},
      {"chain_tolerance_rad", &p.chain_tolerance_rad},
      {"start_tolerance_m", &p.start_tolerance_m},
      {"start_tolerance_rad", &p.start_tolerance_rad},
      {"position_tolerance_m", &p.position_tolerance_m},
      {"orientation_tolerance_rad", &p.orientation_tolerance_rad},
  };
  for (const auto& [key, value] : positive) {
    if (r.read(key, *value)) {
      require_positive(r, key, *value);
    }
  }
  const std::pair<std::string_view, double*> non_negative[] = {
      {"friction", &p.friction},
      {"gravity_m_s2", &p.gravity_m_s2},
      {"pregrasp_distance_m", &p.pregrasp_distance_m},
      {"contact_preload_m", &p.contact_preload_m},
      {"align_time_s", &p.align_time_s},
      {"settle_time_s", &p.settle_time_s},
  };
  for (const auto& [key, value] : non_negative) {
    if (r.read(key, *value)) {
      require_non_negative(r, key, *value);
    }
  }
  if (p.contact_match_angle_rad >= 1.5) {
    r.fail("contact_match_angle_rad", "must be below 1.5");
  }
}

ExecutorConfig executor_config_from_json(const nlohmann::json& j, const std::string& source,
                                         const std::filesystem::path& base_directory) {
  ExecutorConfig config;
  ParamReader reader(j, source);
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
  read_path("model_directory", config.model_directory);
  read_path("workcell", config.workcell_file);
  if (reader.read("pre_world_timeout_s", config.pre_world_timeout_s) &&
      !(config.pre_world_timeout_s >= 0.0)) {
    reader.fail("pre_world_timeout_s", "must not be negative");
  }
  ParamReader executor = reader.object("executor");
  read_executor_params(executor, config.executor);
  ParamReader identification = reader.object("identification");
  relation_classifier::read_identification_params(identification, config.executor.identification);
  reader.finish();
  return config;
}

}  // namespace apo::executor
