// apo-sensor-sim and apo-segmenter as separate processes on the paper scenario (played three
// times faster than real time): the segmenter's events cut the stream into the scenario's three
// tasks at the simulator's ground-truth frames (+-2), and the simulator answers its capture
// requests with range images of the initial scene and after each task.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apo/common/params.hpp"
#include "apo/common/workcell.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/msg/validate.hpp"
#include "process.hpp"
#include "temp_dir.hpp"
#include "test_paths.hpp"

namespace apo {
namespace {

using apo::testing::TempDir;

using namespace std::chrono_literals;

TEST(SensingPipelineTest, SimulatorAndSegmenterProcesses) {
  const TempDir dir;
  const auto truth_file = dir.path() / "truth.json";
  const auto sim_config = dir.path() / "sensor_sim.json";
  std::ofstream(sim_config) << nlohmann::json{
      {"scenario", sensing_test::scenario_file("paper").string()},
      {"time_scale", 3.0},
      {"ground_truth_file",
       truth_file.string()}}.dump();
  const std::string domain = std::to_string(testing::test_domain());
  const std::map<std::string, std::string> env = {{"APO_DOMAIN_ID", domain}};

  dds::Participant participant("sensing-pipeline-test", {.domain_id = testing::test_domain()});
  dds::Loop loop(&participant.health());
  dds::Reader<msg::SegmentEvent> events(participant, dds::kSegmentEvent);
  dds::Reader<msg::RangeImage> ranges(participant, dds::kCameraRange);
  std::map<std::uint64_t, msg::SegmentEvent> latest;  // per segment
  std::vector<msg::RangeImage> captures;
  loop.on(events, [&](msg::SegmentEvent& m) { latest[m.segment_id()] = m; });
  loop.on(ranges, [&](msg::RangeImage& m) { captures.push_back(m); });

  testing::Process segmenter(
      {testing::bin_dir() + "/apo-segmenter", "--config",
       (sensing_test::source_dir() / "services/segmenter/config/segmenter.json").string()},
      env);
  testing::Process simulator(
      {testing::bin_dir() + "/apo-sensor-sim", "--config", sim_config.string()}, env);

  const auto done = [&] {
    int stable = 0;
    for (const auto& [id, e] : latest) {
      stable += e.kind() == msg::SEGMENT_SCENE_STABLE ? 1 : 0;
    }
    return stable == 3 && captures.size() >= 4;
  };
  const auto logs = [&] {
    // Reads what the processes wrote so far (stderr is collected while waiting on it).
    segmenter.wait_for_stderr("\x01", 200ms);
    simulator.wait_for_stderr("\x01", 200ms);
    return "segmenter: " + segmenter.stderr_text() + "\nsimulator: " + simulator.stderr_text();
  };
  ASSERT_TRUE(loop.run_until(done, 90s))
      << "events of " << latest.size() << " segments, " << captures.size() << " captures\n"
      << logs();

  // The boundaries against the ground truth the simulator wrote at start-up.
  const nlohmann::json truth = load_json_file(truth_file);
  ASSERT_EQ(truth["tasks"].size(), 3U);
  for (const auto& task : truth["tasks"]) {
    const std::uint64_t id = task["segment_id"];
    SCOPED_TRACE("segment " + std::to_string(id));
    ASSERT_TRUE(latest.contains(id));
    const msg::SegmentEvent& e = latest[id];
    EXPECT_EQ(e.kind(), msg::SEGMENT_SCENE_STABLE);
    EXPECT_NEAR(static_cast<double>(e.first_frame()), task["first_frame"].get<double>(), 2.0);
    EXPECT_NEAR(static_cast<double>(e.last_frame()), task["last_frame"].get<double>(), 2.0);
  }
  EXPECT_EQ(latest.size(), 3U) << "a false task";

  // The initial capture, then one after each task, each echoing its request.
  ASSERT_EQ(captures.size(), 4U);
  EXPECT_EQ(captures[0].purpose(), msg::CAPTURE_INITIAL);
  EXPECT_EQ(captures[0].header().segment_id(), 0U);
  for (std::size_t i = 1; i < captures.size(); ++i) {
    EXPECT_EQ(captures[i].purpose(), msg::CAPTURE_POST_SEGMENT);
    EXPECT_EQ(captures[i].header().segment_id(), i);
    EXPECT_EQ(captures[i].capture_id(), i + 1);
  }
  // The range images see the scene: the empty table at first, then the stick's top (16 cm up)
  // where the paper scenario's last goal projects.
  const msg::RangeImage& initial = captures[0];
  const std::size_t width = initial.intrinsics().width();
  ASSERT_EQ(initial.depth_m().size(), width * initial.intrinsics().height());
  EXPECT_NEAR(initial.depth_m()[240 * width + 320], 0.8, 0.01);
  const Sensor sensor{.intrinsics = {.width = static_cast<int>(width),
                                     .height = static_cast<int>(initial.intrinsics().height()),
                                     .fx = initial.intrinsics().fx(),
                                     .fy = initial.intrinsics().fy(),
                                     .cx = initial.intrinsics().cx(),
                                     .cy = initial.intrinsics().cy()},
                      .X_WS = dds::from_msg(initial.X_WS())};
  const Pose X_stick = pose_from_json(truth["tasks"][2]["X_WO_post"]);
  const auto pixel = project_to_image(sensor, X_stick * Eigen::Vector3d(0, 0, 0.05));
  ASSERT_TRUE(pixel.has_value());
  const std::size_t i = static_cast<std::size_t>(std::lround(pixel->y())) * width +
                        static_cast<std::size_t>(std::lround(pixel->x()));
  EXPECT_NEAR(captures[3].depth_m()[i], 0.62, 0.01);  // the stick's top at z = 0.18
  EXPECT_NEAR(captures[0].depth_m()[i], 0.8, 0.01);

  simulator.signal(SIGTERM);
  segmenter.signal(SIGTERM);
  EXPECT_EQ(simulator.wait(20s), 0) << logs();
  EXPECT_EQ(segmenter.wait(20s), 0) << logs();
}

}  // namespace
}  // namespace apo
