#include "apo/planner/params.hpp"

#include <gtest/gtest.h>

#include "apo/common/params.hpp"

namespace apo::planner {
namespace {

TEST(PlannerParams, DefaultsAreThePapers) {
  const PlannerParams p;
  EXPECT_DOUBLE_EQ(p.approach_offset_m, 0.03);
  EXPECT_DOUBLE_EQ(p.start_offset_m, 0.01);
  EXPECT_FALSE(p.transport_height_m.has_value());
  const PlannerParams parsed = planner_params_from_json(nlohmann::json::object(), "test");
  EXPECT_DOUBLE_EQ(parsed.approach_offset_m, 0.03);
}

TEST(PlannerParams, ParsesAndRoundTrips) {
  const auto j = nlohmann::json::parse(R"({"approach_offset_m": 0.05, "start_offset_m": 0.02,
      "transport_height_m": 0.4, "collision_margin_m": 0.002, "sample_step_m": 0.01})");
  const PlannerParams p = planner_params_from_json(j, "planner.json");
  EXPECT_DOUBLE_EQ(p.approach_offset_m, 0.05);
  EXPECT_DOUBLE_EQ(p.start_offset_m, 0.02);
  ASSERT_TRUE(p.transport_height_m.has_value());
  EXPECT_DOUBLE_EQ(*p.transport_height_m, 0.4);
  EXPECT_DOUBLE_EQ(p.collision_margin_m, 0.002);
  EXPECT_DOUBLE_EQ(p.sample_step_m, 0.01);
  const PlannerParams again = planner_params_from_json(planner_params_to_json(p), "again");
  EXPECT_EQ(planner_params_to_json(again), planner_params_to_json(p));
}

TEST(PlannerParams, UnknownKeysAndBadValuesAreErrors) {
  const auto error = [](const char* text) {
    try {
      planner_params_from_json(nlohmann::json::parse(text), "planner.json");
    } catch (const ParamError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(R"({"aproach_offset_m": 0.03})").find("unknown key \"aproach_offset_m\""),
            std::string::npos);
  EXPECT_NE(error(R"({"approach_offset_m": -0.01})").find("approach_offset_m"), std::string::npos);
  EXPECT_NE(error(R"({"sample_step_m": 0})").find("must be > 0"), std::string::npos);
  EXPECT_NE(error(R"({"start_offset_m": "1 cm"})").find("expected number"), std::string::npos);
}

}  // namespace
}  // namespace apo::planner
