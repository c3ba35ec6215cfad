#include "apo/common/world_model.hpp"

#include <cmath>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "test_helpers.hpp"

namespace apo {
namespace {

using nlohmann::json;
using test::thrown_message;
using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::IsEmpty;

const ModelLibrary& library() {
  static const ModelLibrary models = ModelLibrary::load_directory(test::models_dir());
  return models;
}

WorldModel sample_world() {
  WorldModel world;
  world.segment_id = 3;
  world.phase = WorldPhase::kPost;
  world.objects.push_back({"work-table", "work_table", Pose::Identity(), 0.0, 1.0, false});
  world.objects.push_back(
      {"stick-1", "stick", make_pose_rpy({0.01, 0.02, 0.05}, 0.1, 0.2, 0.3), 0.0007, 0.93, true});
  world.manipulated_instance_id = "stick-1";
  return world;
}

// world_model_to_json then world_model_from_json gives the same world model.
TEST(WorldModelJsonTest, RoundTrip) {
  const WorldModel world = sample_world();
  const WorldModel back = world_model_from_json(world_model_to_json(world));
  EXPECT_EQ(back.segment_id, 3U);
  EXPECT_EQ(back.phase, WorldPhase::kPost);
  EXPECT_EQ(back.manipulated_instance_id, "stick-1");
  ASSERT_EQ(back.objects.size(), 2U);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.objects[i].instance_id, world.objects[i].instance_id);
    EXPECT_EQ(back.objects[i].model_id, world.objects[i].model_id);
    EXPECT_TRUE(back.objects[i].X_WO.isApprox(world.objects[i].X_WO, 1e-14));
    EXPECT_EQ(back.objects[i].fit_rms_m, world.objects[i].fit_rms_m);
    EXPECT_EQ(back.objects[i].fit_inlier_ratio, world.objects[i].fit_inlier_ratio);
    EXPECT_EQ(back.objects[i].observed, world.objects[i].observed);
  }
}

// The documented format parses; "manipulated" may be null or absent.
TEST(WorldModelJsonTest, ParsesDocumentedFormat) {
  const json j = json::parse(R"({"segment_id": 1, "phase": "pre", "manipulated": null,
      "objects": [{"instance_id": "castle-1", "model_id": "castle",
                   "pose": {"position": [0, 0, 0.04], "orientation": [1, 0, 0, 0]}}]})");
  const WorldModel world = world_model_from_json(j);
  EXPECT_EQ(world.phase, WorldPhase::kPre);
  EXPECT_FALSE(world.manipulated_instance_id.has_value());
  ASSERT_EQ(world.objects.size(), 1U);
  EXPECT_EQ(world.objects[0].fit_inlier_ratio, 1.0);
  EXPECT_THAT(world.validate(library()), IsEmpty());
}

// The writer leaves "manipulated" out when none is marked.
TEST(WorldModelJsonTest, OmitsAbsentManipulated) {
  WorldModel world = sample_world();
  world.manipulated_instance_id.reset();
  EXPECT_FALSE(world_model_to_json(world).contains("manipulated"));
}

// An unknown phase is an error naming the key.
TEST(WorldModelJsonTest, RejectsUnknownPhase) {
  json j = world_model_to_json(sample_world());
  j["phase"] = "during";
  EXPECT_EQ(thrown_message<ParamError>([&] { world_model_from_json(j, "w.json"); }),
            "w.json: key \"phase\": expected \"pre\" or \"post\", got \"during\"");
}

// A malformed pose names its path.
TEST(WorldModelJsonTest, PoseErrorNamesPath) {
  json j = world_model_to_json(sample_world());
  j["objects"][1]["pose"]["position"] = {0, 0};
  EXPECT_THAT(thrown_message<ParamError>([&] { world_model_from_json(j, "w.json"); }),
              HasSubstr("w.json: key \"objects[1].pose.position\": expected array of 3 numbers"));
}

// Unknown keys in an object are rejected.
TEST(WorldModelJsonTest, RejectsUnknownKey) {
  json j = world_model_to_json(sample_world());
  j["objects"][0]["velocity"] = 1.0;
  EXPECT_THAT(thrown_message<ParamError>([&] { world_model_from_json(j, "w.json"); }),
              HasSubstr("unknown key \"objects[0].velocity\""));
}

// find() and manipulated() look instances up.
TEST(WorldModelTest, FindsInstances) {
  WorldModel world = sample_world();
  ASSERT_NE(world.manipulated(), nullptr);
  EXPECT_EQ(world.manipulated()->model_id, "stick");
  ASSERT_NE(world.find("work-table"), nullptr);
  world.find("work-table")->fit_rms_m = 0.5;
  EXPECT_EQ(world.objects[0].fit_rms_m, 0.5);
  EXPECT_EQ(world.find("nothing"), nullptr);
}

// A valid world model has no problems.
TEST(WorldModelTest, ValidWorldPasses) {
  EXPECT_THAT(sample_world().validate(library()), IsEmpty());
}

// An unknown model is reported.
TEST(WorldModelTest, RejectsUnknownModel) {
  WorldModel world = sample_world();
  world.objects[1].model_id = "tower";
  EXPECT_THAT(world.validate(library()),
              Contains(HasSubstr("objects[1] 'stick-1': unknown model 'tower'")));
}

// A duplicate instance id is reported.
TEST(WorldModelTest, RejectsDuplicateInstanceId) {
  WorldModel world = sample_world();
  world.objects[0].instance_id = "stick-1";
  EXPECT_THAT(world.validate(library()), Contains("objects[1] 'stick-1': duplicate instance id"));
}

// A NaN in a pose is reported.
TEST(WorldModelTest, RejectsNanPose) {
  WorldModel world = sample_world();
  world.objects[1].X_WO.translation().y() = std::nan("");
  EXPECT_THAT(world.validate(library()), Contains("objects[1] 'stick-1': the pose is not finite"));
}

// A manipulated id that is not among the objects is reported.
TEST(WorldModelTest, RejectsUnknownManipulated) {
  WorldModel world = sample_world();
  world.manipulated_instance_id = "block-1";
  EXPECT_THAT(world.validate(library()),
              Contains("manipulated: 'block-1' is not among the objects"));
  EXPECT_EQ(world.manipulated(), nullptr);
}

// Fit statistics out of range are reported.
TEST(WorldModelTest, RejectsBadFitStatistics) {
  WorldModel world = sample_world();
  world.objects[1].fit_rms_m = -1.0;
  world.objects[1].fit_inlier_ratio = 1.5;
  const auto problems = world.validate(library());
  EXPECT_THAT(problems, Contains(HasSubstr("fit_rms_m must be >= 0")));
  EXPECT_THAT(problems, Contains(HasSubstr("fit_inlier_ratio must be in [0, 1]")));
}

// The initial world model is the workcell's a priori scene: tables and start poses.
TEST(WorldModelTest, InitialWorldModelFromWorkcell) {
  const Workcell cell = Workcell::load(test::paper_workcell(), library());
  const WorldModel world = initial_world_model(cell);
  EXPECT_EQ(world.segment_id, 1U);
  EXPECT_EQ(world.phase, WorldPhase::kPre);
  EXPECT_FALSE(world.manipulated_instance_id.has_value());
  ASSERT_EQ(world.objects.size(), 5U);
  const ObjectInstance* castle = world.find("castle-1");
  ASSERT_NE(castle, nullptr);
  EXPECT_TRUE(castle->X_WO.isApprox(cell.find("castle-1")->X_WO));
  EXPECT_FALSE(castle->observed);
  EXPECT_THAT(world.validate(library()), IsEmpty());
}

// Phases have names.
TEST(WorldModelTest, PhaseNames) {
  EXPECT_EQ(to_string(WorldPhase::kPre), "pre");
  EXPECT_EQ(parse_world_phase("post"), WorldPhase::kPost);
  EXPECT_FALSE(parse_world_phase("Post").has_value());
}

}  // namespace
}  // namespace apo
