#include "apo/sensor_sim/params.hpp"

#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace apo::sensor_sim {
namespace {

using ::testing::HasSubstr;

std::string error_of(const nlohmann::json& j) {
  try {
    params_from_json(j, "sensor_sim.json", "/base");
  } catch (const ParamError& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

TEST(SensorSimParamsTest, DefaultsWithoutKeys) {
  const SensorSimParams p = params_from_json(nlohmann::json::object(), "x", "/base");
  EXPECT_EQ(p.scenario_file.filename(), "paper.json");
  EXPECT_EQ(p.frame_rate_hz, 30.0);
  EXPECT_EQ(p.time_scale, 1.0);
  EXPECT_TRUE(p.ground_truth_file.empty());
  EXPECT_EQ(p.repeat, 1);
  EXPECT_EQ(p.range_noise.axial_a_m, NoiseParams{}.axial_a_m);
}

TEST(SensorSimParamsTest, ReadsEveryKey) {
  const nlohmann::json j = {
      {"scenario", "../scenarios/corner.json"},
      {"frame_rate_hz", 15.0},
      {"time_scale", 4.0},
      {"seed", 99},
      {"repeat", 40},
      {"ground_truth_file", "truth.json"},
      {"lighting",
       {{"ambient", 0.2}, {"flicker_amplitude", 0.05}, {"light_direction_W", {0, 0, 1}}}},
      {"range_noise", {{"edge_band_px", 2}, {"dropout_probability", 0.01}, {"axial_a_m", 0.002}}}};
  const SensorSimParams p = params_from_json(j, "x", "/base/config");
  EXPECT_EQ(p.scenario_file, "/base/scenarios/corner.json");
  EXPECT_EQ(p.ground_truth_file, "/base/config/truth.json");
  EXPECT_EQ(p.frame_rate_hz, 15.0);
  EXPECT_EQ(p.time_scale, 4.0);
  EXPECT_EQ(p.seed, 99U);
  EXPECT_EQ(p.repeat, 40);
  EXPECT_EQ(p.lighting.ambient, 0.2);
  EXPECT_EQ(p.lighting.flicker_amplitude, 0.05);
  EXPECT_EQ(p.range_noise.edge_band_px, 2);
  EXPECT_EQ(p.range_noise.dropout_probability, 0.01);
  EXPECT_EQ(p.range_noise.axial_a_m, 0.002);
}

TEST(SensorSimParamsTest, RejectsBadKeysAndValues) {
  EXPECT_THAT(error_of({{"framerate", 30}}), HasSubstr("unknown key \"framerate\""));
  EXPECT_THAT(error_of({{"frame_rate_hz", "fast"}}), HasSubstr("expected number"));
  EXPECT_THAT(error_of({{"time_scale", 0}}), HasSubstr("key \"time_scale\": must be in (0, 1000]"));
  for (const int repeat : {0, 100001}) {
    EXPECT_THAT(error_of({{"repeat", repeat}}),
                HasSubstr("key \"repeat\": must be from 1 to 100000"));
  }
  EXPECT_THAT(error_of({{"repeat", 1.5}}), HasSubstr("\"repeat\""));
  EXPECT_THAT(error_of({{"scenario", ""}}), HasSubstr("key \"scenario\": must not be empty"));
  EXPECT_THAT(error_of({{"lighting", {{"ambient", 2.0}}}}),
              HasSubstr("key \"lighting.ambient\": must be in [0, 1]"));
  EXPECT_THAT(error_of({{"lighting", {{"glow", 2.0}}}}),
              HasSubstr("unknown key \"lighting.glow\""));
  EXPECT_THAT(error_of({{"range_noise", {{"max_incidence_rad", 2.0}}}}),
              HasSubstr("key \"range_noise.max_incidence_rad\""));
  EXPECT_THAT(error_of({{"range_noise", {{"edge_band_px", -1}}}}),
              HasSubstr("key \"range_noise.edge_band_px\": must not be negative"));
}

TEST(SensorSimParamsTest, TakeOption) {
  std::vector<std::string> storage = {"apo-sensor-sim", "--domain", "3",     "--ground-truth",
                                      "/tmp/t.json",    "--config", "c.json"};
  std::vector<char*> argv;
  argv.reserve(storage.size() + 1);
  for (std::string& s : storage) {
    argv.push_back(s.data());
  }
  argv.push_back(nullptr);
  int argc = static_cast<int>(storage.size());
  EXPECT_EQ(take_option(argc, argv.data(), "--ground-truth"), "/tmp/t.json");
  ASSERT_EQ(argc, 5);
  EXPECT_STREQ(argv[3], "--config");
  EXPECT_STREQ(argv[4], "c.json");
  EXPECT_EQ(argv[5], nullptr);
  EXPECT_EQ(take_option(argc, argv.data(), "--ground-truth"), std::nullopt);
  std::vector<std::string> last = {"x", "--ground-truth"};
  std::vector<char*> argv2 = {last[0].data(), last[1].data(), nullptr};
  int argc2 = 2;
  EXPECT_THROW(take_option(argc2, argv2.data(), "--ground-truth"), std::invalid_argument);
}

}  // namespace
}  // namespace apo::sensor_sim
