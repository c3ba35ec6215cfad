#include "apo/recognizer/params.hpp"

#include <gtest/gtest.h>

#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

std::filesystem::path config_dir() { return source_dir() / "services" / "recognizer" / "config"; }

TEST(Params, TheShippedConfigHoldsTheDefaults) {
  ParamReader reader(load_json_file(config_dir() / "recognizer_pcl.json"), "recognizer_pcl.json");
  const RecognizerParams p = read_recognizer_params(reader, config_dir());
  ParamReader fitter = reader.object("fitter");
  (void)fitter;  // read by the implementation's factory (pcl_fitter_test)
  EXPECT_EQ(p.model_directory, (source_dir() / "deploy" / "models").lexically_normal());
  EXPECT_EQ(p.workcell_file,
            (source_dir() / "deploy" / "workcells" / "paper.json").lexically_normal());
  const RecognizerConfig defaults;
  EXPECT_EQ(p.config.difference.k_sigma, defaults.difference.k_sigma);
  EXPECT_EQ(p.config.difference.min_region_px, defaults.difference.min_region_px);
  EXPECT_EQ(p.config.noise.a_m, defaults.noise.a_m);
  EXPECT_EQ(p.config.recognition.min_score, defaults.recognition.min_score);
  EXPECT_EQ(p.max_segments, 8);
}

TEST(Params, UnknownKeysAndBadValuesAreErrors) {
  const auto parse = [](const nlohmann::json& j) {
    ParamReader reader(j, "test.json");
    read_recognizer_params(reader, "/base");
    reader.finish();
  };
  EXPECT_NO_THROW(parse({{"workcell", "w.json"}, {"fitter", nlohmann::json::object()}}));
  EXPECT_THROW(parse({{"difference", {{"k_sigmas", 3.0}}}}), ParamError);
  EXPECT_THROW(parse({{"difference", {{"k_sigma", -1.0}}}}), ParamError);
  EXPECT_THROW(parse({{"difference", {{"min_region_px", "many"}}}}), ParamError);
  EXPECT_THROW(parse({{"recognition", {{"min_inlier_ratio", 1.5}}}}), ParamError);
  EXPECT_THROW(parse({{"noise", {{"a_m", 0.0}}}}), ParamError);
  EXPECT_THROW(parse({{"workcell", ""}}), ParamError);
  EXPECT_THROW(parse({{"max_segments", 1}}), ParamError);
  try {
    parse({{"recognition", {{"min_visible_px", 0}}}});
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("recognition.min_visible_px"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace apo::recognizer
