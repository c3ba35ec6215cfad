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

Simulator soak_simulator(int repeat, const nlohmann::json& timing = nullptr) {
  nlohmann::json j = load_json_file(scenario_file("soak"));
  if (!timing.is_null()) {
    j["timing"] = timing;
  }
  const std::filesystem::path folder = scenario_file("soak").parent_path();
  return Simulator(scenario_from_json(j, "soak.json", folder), {.repeat = repeat});
}

// soak played 3 times: tasks 1-4, then 3-4 twice more, a whole number of frames apart. Segment
// ids and frames go on; each later task shows what its task of the first pass showed.
TEST(SimulatorTest, RepeatedPlay) {
  Simulator sim = soak_simulator(3);
  const Playback& play = sim.playback();
  EXPECT_EQ(play.passes, 3);
  EXPECT_EQ(play.loop_first_task, 2U);
  EXPECT_EQ(play.task_count(), 8U);
  EXPECT_DOUBLE_EQ(play.loop_start_s, 2 * 7.3);
  EXPECT_EQ(play.period_frames, 438U);  // 2 x 7.3 s at 30 frames/s
  EXPECT_DOUBLE_EQ(sim.duration_s(), 4 * 7.3 + 2 * 14.6 + 3.0);
  EXPECT_EQ(sim.frame_count(), static_cast<std::uint64_t>(std::floor(sim.duration_s() * 30)) + 1);

  const GroundTruth truth = sim.ground_truth();
  EXPECT_EQ(truth.passes, 3);
  ASSERT_EQ(truth.tasks.size(), 8U);
  const std::vector<int> passes = {1, 1, 1, 1, 2, 2, 3, 3};
  std::vector<std::uint8_t> frame(std::size_t{640} * 480);
  for (std::size_t i = 0; i < truth.tasks.size(); ++i) {
    const TaskTruth& t = truth.tasks[i];
    EXPECT_EQ(t.segment_id, i + 1);
    EXPECT_EQ(t.pass, passes[i]);
    EXPECT_EQ(t.instance_id, i == 0 ? "castle-1" : "block-1");
    EXPECT_TRUE(t.visible);
    if (i < 4) {
      continue;
    }
    // Task 5 is task 3 again, one period later; 6 is 4; 7 is 3 ...
    const TaskTruth& first = truth.tasks[2 + (i % 2)];
    const std::uint64_t shift = (static_cast<std::uint64_t>(t.pass) - 1) * 438;
    EXPECT_EQ(t.first_frame, first.first_frame + shift);
    EXPECT_EQ(t.last_frame, first.last_frame + shift);
    EXPECT_NEAR(t.times.start_s, first.times.start_s + (t.pass - 1) * 14.6, 1e-9);
    EXPECT_TRUE(t.X_WO_pre.isApprox(first.X_WO_pre));
    EXPECT_TRUE(t.X_WO_post.isApprox(first.X_WO_post));
    EXPECT_EQ(t.expected_path, "AA");
    // The same arm in the same frames, nothing just before or after.
    EXPECT_EQ(sim.render_frame(t.first_frame, frame.data(), 640),
              sim.render_frame(first.first_frame, frame.data(), 640));
    EXPECT_EQ(sim.render_frame(t.last_frame, frame.data(), 640),
              sim.render_frame(first.last_frame, frame.data(), 640));
    EXPECT_EQ(sim.render_frame(t.first_frame - 1, frame.data(), 640), 0);
    EXPECT_EQ(sim.render_frame(t.last_frame + 1, frame.data(), 640), 0);
    // The world during the task: its segment, the block carried; after it, the block placed.
    const TaskTimes& times = t.times;
    const WorldModel carrying = sim.world_at(0.5 * (times.reach_end_s + times.carry_end_s));
    EXPECT_EQ(carrying.segment_id, t.segment_id);
    EXPECT_EQ(carrying.manipulated_instance_id, "block-1");
    const WorldModel after = sim.world_at(times.end_s + 0.1);
    EXPECT_EQ(after.segment_id, t.segment_id);
    EXPECT_TRUE(after.find("block-1")->X_WO.isApprox(t.X_WO_post));
  }
  EXPECT_EQ(truth.final_world.segment_id, 8U);
  EXPECT_TRUE(truth.final_world.find("block-1")->X_WO.isApprox(truth.tasks[1].X_WO_post));
  EXPECT_TRUE(truth.final_world.find("castle-1")->X_WO.isApprox(truth.tasks[0].X_WO_post));

  const nlohmann::json j = ground_truth_to_json(truth);
  EXPECT_EQ(j["passes"], 3);
  EXPECT_EQ(j["loop_from_task"], 3);
  EXPECT_EQ(j["tasks"][7]["pass"], 3);
  EXPECT_EQ(j["tasks"][7]["segment_id"], 8);
}

// A loop that is not a whole number of frames long is rounded up to one: the later passes see
// the same frames all the same.
TEST(SimulatorTest, RepeatedPlayOnWholeFrames) {
  Simulator sim = soak_simulator(2, {{"pause_s", 2.51}});
  EXPECT_EQ(sim.playback().period_frames, 439U);  // 2 x 7.31 s = 438.6 frames
  EXPECT_NEAR(sim.playback().period_s, 439.0 / 30.0, 1e-12);
  const GroundTruth truth = sim.ground_truth();
  ASSERT_EQ(truth.tasks.size(), 6U);
  std::vector<std::uint8_t> frame(std::size_t{640} * 480);
  for (std::size_t i = 4; i < 6; ++i) {
    const TaskTruth& first = truth.tasks[i - 2];
    EXPECT_EQ(truth.tasks[i].first_frame, first.first_frame + 439);
    EXPECT_EQ(truth.tasks[i].last_frame, first.last_frame + 439);
    for (std::uint64_t k = first.first_frame - 2; k <= first.last_frame + 2; k += 7) {
      EXPECT_EQ(sim.render_frame(k + 439, frame.data(), 640),
                sim.render_frame(k, frame.data(), 640))
          << k;
    }
  }
}

// One pass is the plain scenario; repeating a scenario that is not cyclic is an error naming the
// first object that does not come back.
TEST(SimulatorTest, RepeatNeedsACyclicScenario) {
  EXPECT_EQ(soak_simulator(1).ground_truth().tasks.size(), 4U);
  EXPECT_EQ(paper_simulator({.repeat = 1}).playback().task_count(), 3U);
  try {
    paper_simulator({.repeat = 2});
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "scenario 'paper' cannot repeat: 'castle-1' does not return to its pose before "
                 "task 1 (it ends 0.687314 m, 0 rad from it)");
  }
  EXPECT_THROW(paper_simulator({.repeat = 0}), std::invalid_argument);
}

TEST(SimulatorTest, RejectsBadFrameRate) {
  EXPECT_THROW(paper_simulator({.frame_rate_hz = 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace apo::sensor_sim
