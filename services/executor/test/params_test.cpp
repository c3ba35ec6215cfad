// The executor's configuration: the shipped file, defaults, and errors naming the key.

#include "apo/common/params.hpp"

#include <filesystem>
#include <iterator>
#include <string>
#include <utility>

#include <gtest/gtest.h>

#include "apo/executor/params.hpp"
#include "apo/planner/params.hpp"
#include "scenes.hpp"

namespace apo::executor {
namespace {

std::filesystem::path config_dir() {
  return std::filesystem::path(testing::source_dir()) / "services" / "executor" / "config";
}

ExecutorConfig parse(const std::string& text) {
  return executor_config_from_json(parse_json(text, "test.json"), "test.json", "/base");
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(ExecutorConfig, TheShippedFileHoldsTheDefaults) {
  const std::filesystem::path file = config_dir() / "executor.json";
  const ExecutorConfig config =
      executor_config_from_json(load_json_file(file), file.string(), config_dir());
  const ExecutorParams defaults;
  EXPECT_EQ(
      config.model_directory,
      (std::filesystem::path(testing::source_dir()) / "deploy" / "models").lexically_normal());
  EXPECT_TRUE(std::filesystem::is_regular_file(config.workcell_file));
  EXPECT_EQ(config.pre_world_timeout_s, 2.0);
  // Every parameter (the file names them all, and the parser reads them all).
  const ExecutorParams& p = config.executor;
  EXPECT_DOUBLE_EQ(p.time_step_s, defaults.time_step_s);
  EXPECT_EQ(p.solver_iterations, defaults.solver_iterations);
  const std::pair<double, double> values[] = {
      {p.collision_margin_m, defaults.collision_margin_m},
      {p.friction, defaults.friction},
      {p.gravity_m_s2, defaults.gravity_m_s2},
      {p.move_speed_m_s, defaults.move_speed_m_s},
      {p.guarded_speed_m_s, defaults.guarded_speed_m_s},
      {p.rotation_speed_rad_s, defaults.rotation_speed_rad_s},
      {p.pregrasp_distance_m, defaults.pregrasp_distance_m},
      {p.contact_preload_m, defaults.contact_preload_m},
      {p.align_time_s, defaults.align_time_s},
      {p.settle_time_s, defaults.settle_time_s},
      {p.contact_distance_m, defaults.contact_distance_m},
      {p.contact_match_angle_rad, defaults.contact_match_angle_rad},
      {p.collision_force_n, defaults.collision_force_n},
      {p.collision_depth_m, defaults.collision_depth_m},
      {p.jam_lag_m, defaults.jam_lag_m},
      {p.jam_angle_rad, defaults.jam_angle_rad},
      {p.release_tolerance_m, defaults.release_tolerance_m},
      {p.release_tolerance_rad, defaults.release_tolerance_rad},
      {p.chain_tolerance_m, defaults.chain_tolerance_m},
      {p.chain_tolerance_rad, defaults.chain_tolerance_rad},
      {p.start_tolerance_m, defaults.start_tolerance_m},
      {p.start_tolerance_rad, defaults.start_tolerance_rad},
      {p.position_tolerance_m, defaults.position_tolerance_m},
      {p.orientation_tolerance_rad, defaults.orientation_tolerance_rad},
  };
  for (std::size_t i = 0; i < std::size(values); ++i) {
    EXPECT_DOUBLE_EQ(values[i].first, values[i].second) << "parameter " << i;
  }
  EXPECT_DOUBLE_EQ(p.identification.classifier.angle_tolerance_rad,
                   defaults.identification.classifier.angle_tolerance_rad);
  EXPECT_DOUBLE_EQ(p.identification.contacts.distance_tolerance_m,
                   defaults.identification.contacts.distance_tolerance_m);
  // The planner checks the gripper's reach for the grasp as far as the executor's.
  EXPECT_DOUBLE_EQ(p.pregrasp_distance_m, planner::PlannerParams{}.grasp_approach_m);
  // Every key of the file's "executor" object is one the parser knows: each with a wrong type
  // is an error about its value, not an unknown key.
  const nlohmann::json shipped = load_json_file(file);
  for (const auto& [key, value] : shipped.at("executor").items()) {
    nlohmann::json broken = shipped;
    broken["executor"][key] = "text";
    std::string error;
    try {
      executor_config_from_json(broken, "broken.json", config_dir());
    } catch (const ParamError& e) {
      error = e.what();
    }
    EXPECT_NE(error.find("executor." + key), std::string::npos) << key << ": " << error;
    EXPECT_EQ(error.find("unknown"), std::string::npos) << key << ": " << error;
  }
}

TEST(ExecutorConfig, MissingKeysKeepTheirDefaults) {
  const ExecutorConfig config = parse(R"({"executor": {"settle_time_s": 1.5}})");
  EXPECT_EQ(config.executor.settle_time_s, 1.5);
  EXPECT_EQ(config.executor.move_speed_m_s, ExecutorParams{}.move_speed_m_s);
  EXPECT_EQ(config.model_directory, ExecutorConfig::default_model_directory());
}

TEST(ExecutorConfig, RelativePathsAreResolvedAgainstTheBase) {
  const ExecutorConfig config = parse(R"({"model_directory": "m", "workcell": "/abs/w.json"})");
  EXPECT_EQ(config.model_directory, std::filesystem::path("/base/m"));
  EXPECT_EQ(config.workcell_file, std::filesystem::path("/abs/w.json"));
}

TEST(ExecutorConfig, BadValuesAndUnknownKeysAreErrorsNamingTheKey) {
  EXPECT_NE(error_of(R"({"executor": {"time_step_s": 0.1}})").find("executor.time_step_s"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"executor": {"guarded_speed_m_s": -1}})").find("must be positive"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"executor": {"solver_iterations": 0}})").find("solver_iterations"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"executor": {"settle_time_s": -0.5}})").find("must not be negative"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"executor": {"settle_time": 0.5}})").find("settle_time"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"speed": 1})").find("speed"), std::string::npos);
  EXPECT_NE(error_of(R"({"pre_world_timeout_s": -1})").find("pre_world_timeout_s"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"executor": {"jam_lag_m": "big"}})").find("jam_lag_m"), std::string::npos);
  EXPECT_NE(
      error_of(R"({"identification": {"contacts": {"distance_tolerance_m": 0}}})").find("distance"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"model_directory": ""})").find("must not be empty"), std::string::npos);
}

}  // namespace
}  // namespace apo::executor
