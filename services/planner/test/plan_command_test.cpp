#include "apo/planner/plan_command.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "apo/common/world_model.hpp"
#include "scenes.hpp"

namespace apo::planner {
namespace {

using testing::at;
using testing::Scene;
using testing::SceneBuilder;

class PlanCommandTest : public ::testing::Test {
 protected:
  PlanCommandTest()
      : dir_(std::filesystem::temp_directory_path() /
             ("planner_plan_command_" + std::to_string(getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name())) {
    std::filesystem::create_directories(dir_);
  }
  ~PlanCommandTest() override { std::filesystem::remove_all(dir_); }

  std::string write(const std::string& name, const nlohmann::json& j) {
    const std::filesystem::path file = dir_ / name;
    std::ofstream(file) << j.dump(2);
    return file.string();
  }

  int run(const std::vector<std::string>& args, const std::string& input = "") {
    std::istringstream in(input);
    out_.str("");
    err_.str("");
    return plan_command(args, in, out_, err_);
  }

  std::filesystem::path dir_;
  std::ostringstream out_;
  std::ostringstream err_;
};

TEST_F(PlanCommandTest, PrintsThePlanOfTheStickIntoTheHole) {
  // The block is on the work table in both worlds; the stick comes from the warehouse table.
  const Scene scene = SceneBuilder()
                          .object("block-2", "block", at(0.1, 0.0, 0.02))
                          .from_warehouse("stick-1", {at(0.1, 0.0, 0.15), at(0.1, 0.0, 0.055)});
  const std::string pre = write("pre.json", world_model_to_json(scene.pre));
  const std::string post = write("post.json", world_model_to_json(scene.post));
  ASSERT_EQ(run({"--pre", pre, "--post", post}), 0) << err_.str();
  const nlohmann::json plan = nlohmann::json::parse(out_.str());
  EXPECT_EQ(plan["status"], "ok");
  EXPECT_EQ(plan["manipulated_instance_id"], "stick-1");
  EXPECT_EQ(plan["goal_relation"], "E");
  EXPECT_EQ(plan["grasp"]["grasp_id"], "top_y");
  ASSERT_EQ(plan["steps"].size(), 3u);
  EXPECT_EQ(plan["steps"][0]["task_model"], "A-to-S");
  EXPECT_EQ(plan["steps"][1]["task_model"], "S-to-S");
  EXPECT_EQ(plan["steps"][2]["task_model"], "S-to-E");
  EXPECT_EQ(plan["steps"][2]["macro"], "insert-into");

  // The post world alone (standard input): the pre world is the workcell's initial scene, which
  // has no block, so the block is only in the post world.
  ASSERT_EQ(run({"--post", "-"}, world_model_to_json(scene.post).dump()), 0) << err_.str();
  EXPECT_EQ(nlohmann::json::parse(out_.str())["steps"].size(), 3u);
}

TEST_F(PlanCommandTest, ParametersComeFromAConfigFile) {
  const Scene scene =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  const std::string post = write("post.json", world_model_to_json(scene.post));
  const std::string config =
      write("planner.json", {{"planner", {{"approach_offset_m", 0.05}, {"start_offset_m", 0.0}}}});
  ASSERT_EQ(run({"--post", post, "--config", config}), 0) << err_.str();
  const nlohmann::json plan = nlohmann::json::parse(out_.str());
  EXPECT_NEAR(plan["steps"][2]["approach_X_WO"]["position"]["z"].get<double>(), 0.09, 1e-12);
  EXPECT_NEAR(plan["steps"][2]["entry_X_WO"]["position"]["z"].get<double>(), 0.09, 1e-12);
}

TEST_F(PlanCommandTest, BadInputAndUsage) {
  const Scene scene =
      SceneBuilder().from_warehouse("castle-1", {at(0.0, 0.0, 0.10), at(0.0, 0.0, 0.04)});
  nlohmann::json post = world_model_to_json(scene.post);
  post["objects"][2]["model_id"] = "dragon";
  const std::string bad = write("bad.json", post);
  EXPECT_EQ(run({"--post", bad}), 1);
  EXPECT_NE(err_.str().find("dragon"), std::string::npos) << err_.str();

  EXPECT_EQ(run({"--post", (dir_ / "missing.json").string()}), 1);
  EXPECT_NE(err_.str().find("missing.json"), std::string::npos) << err_.str();

  EXPECT_EQ(run({}), 2);
  EXPECT_NE(err_.str().find("--post FILE is required"), std::string::npos);
  EXPECT_EQ(run({"--post"}), 2);
  EXPECT_EQ(run({"--frobnicate"}), 2);
  EXPECT_EQ(run({"--help"}), 0);
  EXPECT_NE(out_.str().find("usage: apo plan"), std::string::npos);
}

TEST_F(PlanCommandTest, NoPlanIsPrintedAndExitsOne) {
  // A pocket of four walls on the table (relation H, a blind hole: S-to-E then E-to-H) whose
  // walls leave no room for the block's grasps.
  const Scene scene = SceneBuilder()
                          .box("w1", {-0.05, -0.05, 0.0}, {-0.03, 0.05, 0.04})
                          .box("w2", {0.03, -0.05, 0.0}, {0.05, 0.05, 0.04})
                          .box("w3", {-0.03, -0.05, 0.0}, {0.03, -0.03, 0.04})
                          .box("w4", {-0.03, 0.03, 0.0}, {0.03, 0.05, 0.04})
                          .from_warehouse("block-1", {at(0.0, 0.0, 0.2), at(0.0, 0.0, 0.02)});
  ASSERT_EQ(scene.path_letters(), "SH");
  const std::string post = write("post.json", world_model_to_json(scene.post));
  // The fixtures' models are not in deploy/models: the command gets a directory with them all.
  const std::filesystem::path models = dir_ / "models";
  std::filesystem::create_directories(models);
  for (const std::string& id : scene.models.ids()) {
    std::ofstream(models / (id + ".json")) << object_model_to_json(scene.models.get(id)).dump();
  }
  EXPECT_EQ(run({"--post", post, "--models", models.string()}), 1);
  const nlohmann::json plan = nlohmann::json::parse(out_.str());
  EXPECT_EQ(plan["status"], "failed");
  EXPECT_NE(plan["reason"].get<std::string>().find("no collision-free grasp"), std::string::npos)
      << plan["reason"];
  EXPECT_EQ(plan["steps"][2]["task_model"], "S-to-E");
  EXPECT_EQ(plan["steps"][3]["task_model"], "E-to-H");
  EXPECT_NE(err_.str().find("no plan"), std::string::npos);
}

}  // namespace
}  // namespace apo::planner
