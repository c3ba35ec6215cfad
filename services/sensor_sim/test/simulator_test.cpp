#include "apo/sensor_sim/simulator.hpp"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "test_scenes.hpp"

namespace apo::sensor_sim {
namespace {

using testing::scenario_file;

Simulator paper_simulator(const SimulatorParams& params = {}) {
  return Simulator(load_scenario(scenario_file("paper")), params);
}

double mean_abs_difference(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    sum += std::abs(static_cast<double>(a[i]) - b[i]);
  }
  return sum / static_cast<double>(a.size());
}

TEST(SimulatorTest, TaskTimesFollowTheTiming) {
  const Simulator sim = paper_simulator();
  ASSERT_EQ(sim.task_times().size(), 3U);
  const TaskTimes& first = sim.task_times()[0];
  EXPECT_DOUBLE_EQ(first.start_s, 2.5);
  EXPECT_DOUBLE_EQ(first.reach_end_s, 3.5);
  EXPECT_DOUBLE_EQ(first.carry_end_s, 5.5);
  EXPECT_DOUBLE_EQ(first.place_end_s, 6.3);
  EXPECT_DOUBLE_EQ(first.end_s, 7.3);
  EXPECT_DOUBLE_EQ(sim.task_times()[1].start_s, 7.3 + 2.5);
  EXPECT_DOUBLE_EQ(sim.duration_s(), 3 * 7.3 + 3.0);
  EXPECT_EQ(sim.frame_count(), static_cast<std::uint64_t>(std::floor(sim.duration_s() * 30)) + 1);
}

// Objects start on the warehouse table, move only during their task, and end at their goals.
TEST(SimulatorTest, WorldFollowsTheTasks) {
  const Simulator sim = paper_simulator();
  const Scenario& s = sim.scenario();
  const WorldModel start = sim.world_at(0.0);
  EXPECT_FALSE(start.manipulated_instance_id.has_value());
  EXPECT_TRUE(start.find("castle-1")->X_WO.isApprox(s.workcell.find("castle-1")->X_WO));
  const TaskTimes& t = sim.task_times()[0];
  const WorldModel carrying = sim.world_at(0.5 * (t.reach_end_s + t.carry_end_s));
  EXPECT_EQ(carrying.manipulated_instance_id, "castle-1");
  EXPECT_GT(carrying.find("castle-1")->X_WO.translation().z(), 0.2);  // lifted for transport
  EXPECT_TRUE(carrying.find("block-1")->X_WO.isApprox(s.workcell.find("block-1")->X_WO));
  const WorldModel after = sim.world_at(t.end_s + 0.1);
  EXPECT_TRUE(after.find("castle-1")->X_WO.isApprox(s.tasks[0].X_WO_goal));
  const WorldModel end = sim.world_at(sim.duration_s() + 10.0);
  for (const ScenarioTask& task : s.tasks) {
    EXPECT_TRUE(end.find(task.instance_id)->X_WO.isApprox(task.X_WO_goal)) << task.instance_id;
  }
  // Exactly at the place, the object is at its goal; just before it, within its approach.
  EXPECT_TRUE(sim.world_at(t.place_end_s).find("castle-1")->X_WO.isApprox(s.tasks[0].X_WO_goal));
  const Eigen::Vector3d before =
      sim.world_at(t.place_end_s - 0.1).find("castle-1")->X_WO.translation();
  EXPECT_GT(before.z(), 0.04);
  EXPECT_LT(before.z(), 0.04 + 0.05 + 1e-9);
}

// Every task is visible from its first to its last frame; between tasks no frame shows the arm.
TEST(SimulatorTest, GroundTruthBoundaries) {
  Simulator sim = paper_simulator();
  const GroundTruth truth = sim.ground_truth();
  ASSERT_EQ(truth.tasks.size(), 3U);
  std::vector<std::uint8_t> frame(std::size_t{640} * 480);
  std::uint64_t previous_end = 0;
  for (const TaskTruth& t : truth.tasks) {
    ASSERT_TRUE(t.visible) << t.instance_id;
    EXPECT_GE(sim.frame_time_s(t.first_frame), t.times.start_s);
    EXPECT_LE(sim.frame_time_s(t.last_frame), t.times.end_s);
    EXPECT_LT(t.first_frame + 20, t.last_frame);
    EXPECT_GT(t.first_frame, previous_end + 30);  // a quiet pause between tasks
    EXPECT_GT(sim.render_frame(t.first_frame, frame.data(), 640), 0);
    EXPECT_GT(sim.render_frame(t.last_frame, frame.data(), 640), 0);
    EXPECT_EQ(sim.render_frame(t.last_frame + 1, frame.data(), 640), 0) << t.instance_id;
    previous_end = t.last_frame;
  }
  EXPECT_EQ(truth.tasks[2].segment_id, 3U);
  EXPECT_EQ(truth.tasks[2].expected_path, "SEH");
  EXPECT_EQ(truth.frame_count, sim.frame_count());
  EXPECT_EQ(sim.render_frame(truth.tasks[0].first_frame - 1, frame.data(), 640), 0);
}

// Frames are reproducible; two frames of the quiet scene differ only by noise and flicker.
TEST(SimulatorTest, FramesAreReproducibleAndQuietBetweenTasks) {
  Simulator a = paper_simulator({.seed = 5});
  Simulator b = paper_simulator({.seed = 5});
  std::vector<std::uint8_t> fa(std::size_t{640} * 480);
  std::vector<std::uint8_t> fb(std::size_t{640} * 480);
  std::vector<std::uint8_t> fc(std::size_t{640} * 480);
  a.render_frame(170, fa.data(), 640);
  b.render_frame(170, fb.data(), 640);
  EXPECT_EQ(fa, fb);
  a.render_frame(10, fa.data(), 640);
  a.render_frame(11, fc.data(), 640);
  EXPECT_LT(mean_abs_difference(fa, fc), 6.0);
  EXPECT_GT(mean_abs_difference(fa, fc), 0.5);
  a.render_frame(170, fb.data(), 640);  // the arm is in view
  EXPECT_GT(mean_abs_difference(fa, fb), 4.0);
}

// A capture after the last task sees the stick where its goal projects, deterministically.
TEST(SimulatorTest, RangeCaptureOfTheFinalScene) {
  const Simulator sim = paper_simulator();
  const RangeImageData image = sim.capture_range(sim.duration_s(), 3);
  const Scenario& s = sim.scenario();
  const Eigen::Vector3d p_WT = s.tasks[2].X_WO_goal * Eigen::Vector3d(0, 0, 0.05);
  const auto pixel = project_to_image(s.workcell.range_sensor, p_WT);
  ASSERT_TRUE(pixel.has_value());
  const int u = static_cast<int>(std::lround(pixel->x()));
  const int v = static_cast<int>(std::lround(pixel->y()));
  const WorldModel world = sim.world_at(sim.duration_s());
  ASSERT_GE(image.label(u, v), 0);
  EXPECT_EQ(world.objects[static_cast<std::size_t>(image.label(u, v))].instance_id, "stick-1");
  EXPECT_NEAR(image.depth(u, v), 0.8 - 0.18, 0.01);  // the stick's top at z = 0.18
  EXPECT_EQ(sim.capture_range(sim.duration_s(), 3).depth_m.size(), image.depth_m.size());
  EXPECT_GT(image.return_count(), 0.95 * 640 * 480);
}

TEST(SimulatorTest, GroundTruthFile) {
  Simulator sim = paper_simulator();
  const auto file =
      std::filesystem::temp_directory_path() / ("apo-truth-" + std::to_string(getpid()) + ".json");
  write_ground_truth(sim.ground_truth(), file);
  const nlohmann::json j = load_json_file(file);
  std::filesystem::remove(file);
  EXPECT_EQ(j["scenario"], "paper");
  ASSERT_EQ(j["tasks"].size(), 3U);
  EXPECT_EQ(j["tasks"][1]["instance_id"], "block-1");
  EXPECT_EQ(j["tasks"][1]["model_id"], "block");
  EXPECT_TRUE(j["tasks"][1]["visible"].get<bool>());
  EXPECT_GT(j["tasks"][1]["last_frame"].get<int>(), j["tasks"][1]["first_frame"].get<int>());
  EXPECT_EQ(pose_from_json(j["tasks"][1]["X_WO_post"]).translation().z(), 0.10);
  EXPECT_EQ(world_model_from_json(j["final_world"]).objects.size(), 5U);
  EXPECT_THROW(write_ground_truth(sim.ground_truth(), "/nonexistent/dir/truth.json"),
               std::runtime_error);
}

TEST(SimulatorTest, RejectsBadFrameRate) {
  EXPECT_THROW(paper_simulator({.frame_rate_hz = 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace apo::sensor_sim
