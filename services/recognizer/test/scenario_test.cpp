// Every task of every shipped scenario, captured by the simulator with its noise model: the PCL
// recognizer chained from the a priori scene identifies the manipulated instance and fits its
// pose within 3 mm and 2 degrees (the benchmark's 95th-percentile bounds). A task whose object
// ends up hidden from the range finder (the bridge's last block, under the castle) cannot be
// recognized: the recognizer must say so (nothing appeared) rather than guess.

#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

#include <gtest/gtest.h>

#include "apo/recognizer/pcl_fitter.hpp"
#include "apo/recognizer/recognizer.hpp"
#include "apo/recognizer/render.hpp"
#include "apo/sensor_sim/simulator.hpp"
#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes

class ScenarioTest : public ::testing::TestWithParam<std::string> {};

// The pixels of `instance_id` the range finder sees in `world` (clean ray cast).
int visible_pixels(const WorldModel& world, const std::string& instance_id,
                   const ModelLibrary& library, const Sensor& sensor) {
  std::vector<ModelShape> shapes;
  shapes.reserve(world.objects.size());
  std::vector<PlacedShape> placed;
  int target = -1;
  for (const ObjectInstance& o : world.objects) {
    shapes.emplace_back(library.get(o.model_id));
  }
  for (std::size_t i = 0; i < world.objects.size(); ++i) {
    placed.push_back({&shapes[i], world.objects[i].X_WO});
    if (world.objects[i].instance_id == instance_id) {
      target = static_cast<int>(i);
    }
  }
  std::vector<int> index;
  render_depth(placed, sensor.intrinsics, sensor.X_WS, &index);
  return static_cast<int>(std::count(index.begin(), index.end(), target));
}

TEST_P(ScenarioTest, EveryTaskIsRecognized) {
  sensor_sim::Simulator sim(
      sensor_sim::load_scenario(deploy_dir() / "scenarios" / (GetParam() + ".json")), {});
  const sensor_sim::GroundTruth truth = sim.ground_truth();
  const Workcell& cell = sim.scenario().workcell;
  PclFaceFitter fitter;
  fitter.prepare(sim.scenario().models);
  Recognizer recognizer(sim.scenario().models, cell, fitter, {});

  DepthImage pre = to_depth_image(sim.capture_range(0.0, 100));
  WorldModel pre_world = initial_world_model(cell);
  EXPECT_TRUE(recognizer.check_initial(pre, pre_world).empty());
  for (const sensor_sim::TaskTruth& task : truth.tasks) {
    SCOPED_TRACE("segment " + std::to_string(task.segment_id) + ": " + task.instance_id);
    const DepthImage post =
        to_depth_image(sim.capture_range(task.times.end_s + 0.5, 100 + task.segment_id));
    pre_world.segment_id = task.segment_id;
    pre_world.phase = WorldPhase::kPre;
    pre_world.manipulated_instance_id.reset();
    const Recognition r = recognizer.recognize(task.segment_id, pre, post, pre_world);
    const WorldModel truth_post = moved(pre_world, task.instance_id, task.X_WO_post);
    if (visible_pixels(truth_post, task.instance_id, sim.scenario().models, cell.range_sensor) <
        20) {
      EXPECT_FALSE(r.post);
      EXPECT_NE(r.error.find("nothing appeared"), std::string::npos) << r.error;
      pre = post;
      pre_world = truth_post;
      continue;
    }
    ASSERT_TRUE(r.post) << r.error;
    EXPECT_EQ(r.instance_id, task.instance_id);
    const ObjectModel& model = sim.scenario().models.get(task.model_id);
    const PoseError e = symmetric_pose_error(model, task.X_WO_post, r.fit.X_WO);
    EXPECT_LT(e.translation_m, 0.003);
    EXPECT_LT(e.rotation_rad, 2.0 * M_PI / 180.0);
    // The rest of the world is as before.
    for (const ObjectInstance& o : r.post->objects) {
      if (o.instance_id != task.instance_id) {
        EXPECT_TRUE(o.X_WO.isApprox(pre_world.find(o.instance_id)->X_WO)) << o.instance_id;
      }
    }
    pre = post;
    pre_world = *r.post;
  }
}

INSTANTIATE_TEST_SUITE_P(Shipped, ScenarioTest,
                         ::testing::Values("paper", "paper_crenel", "corner", "slot", "bridge",
                                           "channel_a", "channel_b", "channel_c", "channel_d"));

}  // namespace
}  // namespace apo::recognizer
