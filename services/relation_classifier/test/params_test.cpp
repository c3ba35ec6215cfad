#include "apo/relation_classifier/params.hpp"

#include <string>

#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "scenes.hpp"

namespace apo::relation_classifier {
namespace {

TEST(relation_params, DefaultsPointAtTheSourceTree) {
  const RelationClassifierParams p = params_from_json(nlohmann::json::object(), "test", "/tmp");
  EXPECT_TRUE(std::filesystem::is_directory(p.model_directory)) << p.model_directory;
  EXPECT_TRUE(std::filesystem::is_regular_file(p.workcell_file)) << p.workcell_file;
  EXPECT_DOUBLE_EQ(p.identification.contacts.distance_tolerance_m, 1e-3);
}

TEST(relation_params, ShippedConfigHasTheDefaultsAndResolvesItsPaths) {
  const std::filesystem::path file =
      testing::source_dir() / "services/relation_classifier/config/relation_classifier.json";
  const RelationClassifierParams p =
      params_from_json(load_json_file(file), file.string(), file.parent_path());
  EXPECT_EQ(std::filesystem::canonical(p.model_directory),
            std::filesystem::canonical(testing::models_dir()));
  EXPECT_EQ(std::filesystem::canonical(p.workcell_file),
            std::filesystem::canonical(testing::workcell_file()));
  const IdentificationParams defaults;
  EXPECT_DOUBLE_EQ(p.identification.contacts.distance_tolerance_m,
                   defaults.contacts.distance_tolerance_m);
  EXPECT_DOUBLE_EQ(p.identification.contacts.angle_tolerance_rad,
                   defaults.contacts.angle_tolerance_rad);
  EXPECT_DOUBLE_EQ(p.identification.contacts.min_overlap_area_m2,
                   defaults.contacts.min_overlap_area_m2);
  EXPECT_DOUBLE_EQ(p.identification.classifier.angle_tolerance_rad,
                   defaults.classifier.angle_tolerance_rad);
  EXPECT_DOUBLE_EQ(p.identification.path.detach_distance_m, defaults.path.detach_distance_m);
  EXPECT_DOUBLE_EQ(p.identification.path.lateral_margin_m, defaults.path.lateral_margin_m);
  EXPECT_DOUBLE_EQ(p.identification.path.max_lateral_travel_m, defaults.path.max_lateral_travel_m);
  EXPECT_EQ(p.identification.path.max_steps, defaults.path.max_steps);
}

TEST(relation_params, AbsolutePathsStay) {
  const auto p = params_from_json({{"model_directory", "/opt/models"}}, "test", "/etc/apo");
  EXPECT_EQ(p.model_directory, "/opt/models");
  const auto q = params_from_json({{"workcell", "cells/a.json"}}, "test", "/etc/apo");
  EXPECT_EQ(q.workcell_file, "/etc/apo/cells/a.json");
}

TEST(relation_params, ErrorsNameTheKey) {
  const auto error = [](const nlohmann::json& j) -> std::string {
    try {
      params_from_json(j, "rc.json", "/tmp");
    } catch (const ParamError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error({{"contact", nlohmann::json::object()}}).find("unknown key \"contact\""),
            std::string::npos);
  EXPECT_NE(error({{"contacts", {{"distance_tolerance", 1}}}}).find("contacts.distance_tolerance"),
            std::string::npos);
  EXPECT_NE(error({{"contacts", {{"distance_tolerance_m", -1}}}}).find("must be positive"),
            std::string::npos);
  EXPECT_NE(error({{"path", {{"max_steps", 0}}}}).find("path.max_steps"), std::string::npos);
  EXPECT_NE(error({{"classifier", {{"angle_tolerance_rad", "x"}}}}).find("expected number"),
            std::string::npos);
  EXPECT_NE(error({{"model_directory", ""}}).find("must not be empty"), std::string::npos);
}

}  // namespace
}  // namespace apo::relation_classifier
