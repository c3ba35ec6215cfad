// §IV-A on every shipped scenario: the simulator renders each frame with sensor noise, drift and
// flicker, the segmenter core cuts the stream, and every task must be found within +-2 frames of
// its true boundaries (the first and last frame in which the arm is visible), with no false task,
// one post capture per task and the initial capture before the first.

#include <cstdlib>
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "apo/segmenter/segmenter.hpp"
#include "apo/sensor_sim/simulator.hpp"
#include "test_paths.hpp"

namespace apo {
namespace {

struct Lighting {
  std::string name;
  sensor_sim::LightingParams params;
};

// The simulator's defaults, and harsher conditions: twice the sensor noise, 8 % flicker, 2 %
// random gain per frame and a 10 % drift over 7 s.
std::vector<Lighting> lightings() {
  sensor_sim::LightingParams harsh;
  harsh.noise_sigma = 4.0;
  harsh.flicker_amplitude = 0.08;
  harsh.gain_jitter = 0.02;
  harsh.drift_amplitude = 0.1;
  harsh.drift_period_s = 7.0;
  return {{"default", {}}, {"harsh", harsh}};
}

struct Case {
  std::string scenario;
  Lighting lighting;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  for (const std::string& s : sensing_test::shipped_scenarios()) {
    for (const Lighting& l : lightings()) {
      out.push_back({s, l});
    }
  }
  return out;
}

// Names the case in test listings (instead of its bytes).
// NOLINTNEXTLINE(readability-identifier-naming): the name GoogleTest looks for
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.scenario << " (" << c.lighting.name << ")";
}

class SegmentationTest : public ::testing::TestWithParam<Case> {};

TEST_P(SegmentationTest, FindsEveryTaskWithinTwoFrames) {
  const Case& c = GetParam();
  sensor_sim::Simulator sim(sensor_sim::load_scenario(sensing_test::scenario_file(c.scenario)),
                            {.lighting = c.lighting.params, .seed = 17});
  const sensor_sim::GroundTruth truth = sim.ground_truth();
  segmenter::Segmenter segmenter;
  std::vector<segmenter::SegmentEvent> stable;
  std::vector<segmenter::SegmentEvent> started;
  std::vector<segmenter::CaptureCommand> captures;
  cv::Mat frame(sim.camera().camera().intrinsics.height, sim.camera().camera().intrinsics.width,
                CV_8UC1);
  // Two seconds beyond the scenario's end, so the last task settles.
  const std::uint64_t frames = truth.frame_count + 60;
  for (std::uint64_t k = 0; k < frames; ++k) {
    sim.render_frame(k, frame.data, frame.step);
    const auto stamp = static_cast<std::uint64_t>(sim.frame_time_s(k) * 1e9);
    const segmenter::FrameResult r =
        segmenter.process({.index = k, .stamp_ns = stamp, .image = frame});
    for (const segmenter::SegmentEvent& e : r.events) {
      (e.kind == segmenter::EventKind::kSceneStable ? stable : started).push_back(e);
    }
    captures.insert(captures.end(), r.captures.begin(), r.captures.end());
  }

  ASSERT_EQ(stable.size(), truth.tasks.size()) << "tasks found: " << segmenter.segments();
  EXPECT_EQ(segmenter.segments(), truth.tasks.size()) << "a false task";
  for (std::size_t i = 0; i < truth.tasks.size(); ++i) {
    const sensor_sim::TaskTruth& t = truth.tasks[i];
    SCOPED_TRACE(c.scenario + " task " + std::to_string(i + 1) + " (" + t.instance_id + ")");
    ASSERT_TRUE(t.visible);
    EXPECT_EQ(stable[i].segment_id, t.segment_id);
    EXPECT_NEAR(static_cast<double>(stable[i].first_frame), static_cast<double>(t.first_frame),
                2.0);
    EXPECT_NEAR(static_cast<double>(stable[i].last_frame), static_cast<double>(t.last_frame), 2.0);
  }
  ASSERT_EQ(captures.size(), truth.tasks.size() + 1);
  EXPECT_EQ(captures[0].purpose, segmenter::CapturePurpose::kInitial);
  for (std::size_t i = 1; i < captures.size(); ++i) {
    EXPECT_EQ(captures[i].purpose, segmenter::CapturePurpose::kPostSegment);
    EXPECT_EQ(captures[i].segment_id, i);
  }
}

INSTANTIATE_TEST_SUITE_P(ShippedScenarios, SegmentationTest, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                           return info.param.scenario + "_" + info.param.lighting.name;
                         });

}  // namespace
}  // namespace apo
