#include "apo/sensor_sim/scenario.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "temp_dir.hpp"
#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

using apo::testing::TempDir;

using testing::box_model;
using testing::deploy_dir;
using ::testing::HasSubstr;
using testing::scenario_file;

std::string thrown_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

// A minimal valid scenario on the paper workcell, as JSON to modify.
nlohmann::json paper_json() {
  return {{"name", "test"},
          {"workcell", (deploy_dir() / "workcells" / "paper.json").string()},
          {"tasks",
           {{{"object", "castle-1"},
             {"goal", {{"position", {0.0, 0.0, 0.04}}, {"rpy_rad", {0.0, 0.0, 0.0}}}}}}}};
}

Scenario parse(const nlohmann::json& j) { return scenario_from_json(j, "test.json", deploy_dir()); }

std::string error_of(const nlohmann::json& j) {
  return thrown_message([&] { parse(j); });
}

// Every shipped scenario loads and states the path each task is expected to produce.
TEST(ScenarioTest, ShippedScenariosLoad) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(deploy_dir() / "scenarios")) {
    if (entry.path().extension() != ".json") {
      continue;
    }
    ++count;
    const Scenario s = load_scenario(entry.path());
    EXPECT_EQ(s.name + ".json", entry.path().filename().string());
    EXPECT_FALSE(s.description.empty()) << s.name;
    ASSERT_FALSE(s.tasks.empty()) << s.name;
    for (const ScenarioTask& t : s.tasks) {
      EXPECT_FALSE(t.expected_path.empty()) << s.name << " " << t.instance_id;
      EXPECT_FALSE(t.grasp_id.empty());
    }
  }
  EXPECT_EQ(count, 10);
}

// The paper's demonstration with physically right goals: the castle stands on the table, the
// block's bottom lies on the castle's merlons, the stick passes through the block's hole and
// stands on the crenel floor below it.
TEST(ScenarioTest, PaperScenarioGoalsArePhysicallyRight) {
  const Scenario s = load_scenario(scenario_file("paper"));
  ASSERT_EQ(s.tasks.size(), 3U);
  EXPECT_EQ(s.tasks[0].instance_id, "castle-1");
  EXPECT_EQ(s.tasks[1].instance_id, "block-1");
  EXPECT_EQ(s.tasks[2].instance_id, "stick-1");
  EXPECT_EQ(s.tasks[2].expected_path, "SEH");
  const ObjectModel& table = s.models.get("work_table");
  const ObjectModel& castle = s.models.get("castle");
  const ObjectModel& block = s.models.get("block");
  const ObjectModel& stick = s.models.get("stick");
  const Pose X_castle = s.tasks[0].X_WO_goal;
  const Pose X_block = s.tasks[1].X_WO_goal;
  const Pose X_stick = s.tasks[2].X_WO_goal;
  // Resting: touching (overlap 0), not penetrating.
  EXPECT_NEAR(overlap_depth(castle, X_castle, table, Pose::Identity()), 0.0, 1e-9);
  EXPECT_NEAR(overlap_depth(block, X_block, castle, X_castle), 0.0, 1e-9);
  EXPECT_NEAR(overlap_depth(stick, X_stick, castle, X_castle), 0.0, 1e-9);  // merlon top
  // The stick is inside the hole: 0.2 mm from each hole face, never into the block.
  EXPECT_NEAR(overlap_depth(stick, X_stick, block, X_block), -0.0002, 1e-9);
  EXPECT_NEAR(X_stick.translation().z() - 0.05, 0.08, 1e-12);  // bottom on the merlon top
  EXPECT_GT(X_stick.translation().z() + 0.05, X_block.translation().z() + 0.02);  // sticks out
}

TEST(ScenarioTest, TimingDefaultsAndOverrides) {
  nlohmann::json j = paper_json();
  j["timing"] = {{"pause_s", 1.0}, {"carry_s", 3.0}};
  j["tasks"][0]["timing"] = {{"leave_s", 0.5}};
  j["end_s"] = 1.5;
  const Scenario s = parse(j);
  EXPECT_EQ(s.end_s, 1.5);
  EXPECT_EQ(s.tasks[0].timing.pause_s, 1.0);
  EXPECT_EQ(s.tasks[0].timing.carry_s, 3.0);
  EXPECT_EQ(s.tasks[0].timing.leave_s, 0.5);
  EXPECT_EQ(s.tasks[0].timing.reach_s, TaskTiming{}.reach_s);
  EXPECT_EQ(s.tasks[0].grasp_id, "top_center");  // the model's first grasp
  EXPECT_TRUE(s.tasks[0].approach_m.isApprox(Eigen::Vector3d(0, 0, 0.05)));
  EXPECT_EQ(s.workcell.name, "paper");
  EXPECT_EQ(s.model_directory, (deploy_dir() / "models").lexically_normal());
}

TEST(ScenarioTest, UnknownObjectIsAnError) {
  nlohmann::json j = paper_json();
  j["tasks"][0]["object"] = "tower-1";
  EXPECT_THAT(error_of(j), HasSubstr("test.json: key \"tasks[0].object\": unknown instance "
                                     "'tower-1' (movable: castle-1, block-1, stick-1)"));
  j["tasks"][0]["object"] = "work-table";
  EXPECT_THAT(error_of(j), HasSubstr("'work-table' is a fixed object and cannot be moved"));
}

// A workcell naming a model the library does not have is reported with the scenario's key.
TEST(ScenarioTest, UnknownModelIsAnError) {
  const TempDir dir;
  nlohmann::json cell = load_json_file(deploy_dir() / "workcells" / "paper.json");
  cell["start_objects"][0]["model_id"] = "tower";
  const auto file = dir.path() / "cell.json";
  std::ofstream(file) << cell.dump();
  nlohmann::json j = paper_json();
  j["workcell"] = file.string();
  j["models"] = (deploy_dir() / "models").string();
  const std::string error = error_of(j);
  EXPECT_THAT(error, HasSubstr("test.json: key \"workcell\""));
  EXPECT_THAT(error, HasSubstr("unknown model 'tower'"));
}

TEST(ScenarioTest, ObjectPlacedInsideAnotherIsAnError) {
  nlohmann::json j = paper_json();
  j["tasks"].push_back({{"object", "block-1"},
                        {"goal", {{"position", {0.0, 0.0, 0.07}}, {"rpy_rad", {0.0, 0.0, 0.0}}}}});
  EXPECT_THAT(error_of(j), HasSubstr("key \"tasks[1].goal\": 'block-1' at its goal is inside "
                                     "'castle-1' (overlap 0.02 m)"));
  // Sunk into the table.
  j = paper_json();
  j["tasks"][0]["goal"]["position"] = {0.0, 0.0, 0.03};
  EXPECT_THAT(error_of(j), HasSubstr("is inside 'work-table'"));
}

TEST(ScenarioTest, FloatingObjectIsAnError) {
  nlohmann::json j = paper_json();
  j["tasks"][0]["goal"]["position"] = {0.0, 0.0, 0.2};
  EXPECT_THAT(error_of(j), HasSubstr("'castle-1' at its goal touches no other object"));
}

TEST(ScenarioTest, BadValuesAreErrors) {
  nlohmann::json j = paper_json();
  j["tasks"][0]["timing"] = {{"carry_s", 0.0}};
  EXPECT_THAT(error_of(j), HasSubstr("key \"tasks[0].timing.carry_s\": must be positive"));
  j = paper_json();
  j["tasks"][0]["expected_path"] = "SAX";
  EXPECT_THAT(error_of(j), HasSubstr("key \"tasks[0].expected_path\""));
  j = paper_json();
  j["tasks"][0]["grasp"] = "handle";
  EXPECT_THAT(error_of(j), HasSubstr("model 'castle' has no grasp 'handle'"));
  j = paper_json();
  j["tasks"][0]["colour"] = "red";
  EXPECT_THAT(error_of(j), HasSubstr("unknown key \"tasks[0].colour\""));
  j = paper_json();
  j["tasks"] = nlohmann::json::array();
  EXPECT_THAT(error_of(j), HasSubstr("must list at least one task"));
  j = paper_json();
  j["arm"] = {{"forearm_m", -0.1}};
  EXPECT_THAT(error_of(j), HasSubstr("key \"arm.forearm_m\": must be positive"));
  j = paper_json();
  j.erase("workcell");
  EXPECT_THAT(error_of(j), HasSubstr("\"workcell\""));
  EXPECT_THAT(thrown_message([] { load_scenario("/nonexistent/scenario.json"); }),
              HasSubstr("/nonexistent/scenario.json"));
}

// The soak scenario as JSON to modify (its workcell named absolutely).
nlohmann::json soak_json() {
  nlohmann::json j = load_json_file(scenario_file("soak"));
  j["workcell"] = (deploy_dir() / "workcells" / "paper.json").string();
  return j;
}

// soak.json sets the scene up with tasks 1 and 2 and loops over tasks 3 and 4, which bring the
// block back to where it was: it can repeat; the paper's tasks cannot (nothing comes back).
TEST(ScenarioTest, LoopFromTask) {
  const Scenario soak = load_scenario(scenario_file("soak"));
  ASSERT_EQ(soak.tasks.size(), 4U);
  EXPECT_EQ(soak.loop_first_task, 2U);
  EXPECT_EQ(first_not_returning(soak), std::nullopt);
  const Scenario paper = load_scenario(scenario_file("paper"));
  EXPECT_EQ(paper.loop_first_task, 0U);
  EXPECT_EQ(first_not_returning(paper),
            "'castle-1' does not return to its pose before task 1 (it ends 0.687314 m, 0 rad "
            "from it)");
  // The whole soak scenario is not a loop: the castle and the block came from the warehouse.
  Scenario whole = load_scenario(scenario_file("soak"));
  whole.loop_first_task = 0;
  EXPECT_THAT(first_not_returning(whole).value_or(""), HasSubstr("'castle-1' does not return"));
}

TEST(ScenarioTest, LoopThatDoesNotReturnIsAnError) {
  nlohmann::json j = soak_json();
  j["tasks"][3]["goal"]["position"] = {0.14, 0.1, 0.02};  // 1 cm beside where it was
  EXPECT_THAT(error_of(j),
              HasSubstr("test.json: key \"loop_from_task\": the loop is not cyclic: 'block-1' "
                        "does not return to its pose before task 3 (it ends 0.01 m, 0 rad from "
                        "it)"));
  j = soak_json();
  j["tasks"][3]["goal"]["rpy_rad"] = {0.0, 0.0, 0.5 * testing::kPi};  // turned a quarter
  EXPECT_THAT(error_of(j), HasSubstr("'block-1' does not return to its pose before task 3"));
  j = soak_json();
  j["tasks"][3]["goal"]["position"] = {0.130004, 0.1, 0.02};  // 4 um: within the tolerance
  EXPECT_EQ(parse(j).loop_first_task, 2U);
  for (const int bad : {0, 5}) {
    j = soak_json();
    j["loop_from_task"] = bad;
    EXPECT_THAT(error_of(j),
                HasSubstr("key \"loop_from_task\": must be a task number from 1 to 4"));
  }
  j = soak_json();
  j["loop_from_task"] = 1;  // the castle never goes back to the warehouse table
  EXPECT_THAT(error_of(j), HasSubstr("'castle-1' does not return to its pose before task 1"));
}

// overlap_depth: positive when interpenetrating, zero when touching, minus the gap when apart,
// also for rotated objects (edge-edge axes).
TEST(ScenarioTest, OverlapDepth) {
  const ObjectModel cube = box_model("cube", {-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5});
  const auto at = [](double x, double y, double z, double yaw = 0.0) {
    return make_pose_rpy({x, y, z}, 0, 0, yaw);
  };
  EXPECT_NEAR(overlap_depth(cube, at(0, 0, 0), cube, at(0.8, 0, 0)), 0.2, 1e-12);
  EXPECT_NEAR(overlap_depth(cube, at(0, 0, 0), cube, at(1.0, 0, 0)), 0.0, 1e-12);
  EXPECT_NEAR(overlap_depth(cube, at(0, 0, 0), cube, at(1.3, 0, 0)), -0.3, 1e-12);
  // Turned by 45 degrees about z, its edge is sqrt(2)/2 from its centre.
  EXPECT_NEAR(overlap_depth(cube, at(0, 0, 0), cube,
                            at(0.5 + std::sqrt(0.5) + 0.1, 0, 0, 0.785398163397448)),
              -0.1, 1e-9);
}

}  // namespace
}  // namespace apo::sensor_sim
