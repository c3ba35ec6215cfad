// The recognizer's topic contract, checked against every built implementation as a real process
// (its systemd/launch command line): range images in on apo/camera/range, world models out on
// apo/world/model, health on apo/status.
//  - the initial capture gives WorldModel(1, PRE): the a priori scene, nothing manipulated;
//  - each post capture gives WorldModel(k, PRE) (the previous post world) and WorldModel(k, POST)
//    with the manipulated object identified among the movable models, its pose within 3 mm and
//    2 degrees (symmetry-aware), marked, observed, with fit residuals; every other object kept;
//  - bad captures (a size mismatch, an all-NaN image, a post capture without a segment id) are
//    dropped and counted in apo/status while the process keeps running and still recognizes the
//    next task.

#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "apo/dds/writer.hpp"
#include "apo/sensor_sim/range_renderer.hpp"
#include "apo/sensor_sim/scene.hpp"
#include "process.hpp"

namespace apo {
namespace {

using namespace std::chrono_literals;

std::filesystem::path source_dir() {
  const char* s = std::getenv("APO_SOURCE_DIR");
  return s != nullptr && *s != '\0' ? std::filesystem::path(s)
                                    : std::filesystem::path(APO_TEST_SOURCE_DIR);
}

std::vector<std::string> implementations() {
  std::vector<std::string> out;
  std::stringstream list(APO_RECOGNIZER_IMPLEMENTATIONS);
  for (std::string impl; std::getline(list, impl, ',');) {
    out.push_back(impl);
  }
  return out;
}

const ModelLibrary& models() {
  static const ModelLibrary m = ModelLibrary::load_directory(source_dir() / "deploy" / "models");
  return m;
}

const Workcell& workcell() {
  static const Workcell w =
      Workcell::load(source_dir() / "deploy" / "workcells" / "paper.json", models());
  return w;
}

// The range image message the simulated range finder sends of `world`.
msg::RangeImage capture(const WorldModel& world, std::uint64_t seed, msg::CapturePurpose purpose,
                        std::uint64_t segment_id, std::uint64_t capture_id) {
  const sensor_sim::Scene scene = sensor_sim::Scene::from_world_model(world, models());
  const sensor_sim::RangeImageData r =
      sensor_sim::render_range(scene, workcell().range_sensor, sensor_sim::NoiseParams{}, seed);
  msg::RangeImage m;
  m.header().stamp_ns(dds::now_ns());
  m.header().sequence_number(capture_id);
  m.header().frame_id("sensor");
  m.header().segment_id(segment_id);
  m.capture_id(capture_id);
  m.purpose(purpose);
  m.intrinsics().width(static_cast<std::uint32_t>(r.intrinsics.width));
  m.intrinsics().height(static_cast<std::uint32_t>(r.intrinsics.height));
  m.intrinsics().fx(r.intrinsics.fx);
  m.intrinsics().fy(r.intrinsics.fy);
  m.intrinsics().cx(r.intrinsics.cx);
  m.intrinsics().cy(r.intrinsics.cy);
  m.X_WS(dds::to_msg(r.X_WS));
  m.min_depth_m(r.min_depth_m);
  m.max_depth_m(r.max_depth_m);
  m.depth_m(r.depth_m);
  return m;
}

WorldModel moved(WorldModel w, const std::string& id, const Pose& X_WO) {
  w.find(id)->X_WO = X_WO;
  return w;
}

class RecognizerContractTest : public ::testing::TestWithParam<std::string> {
 protected:
  RecognizerContractTest()
      : participant_("recognizer-contract-test", {.domain_id = testing::test_domain()}),
        loop_(&participant_.health()),
        writer_(participant_, dds::kCameraRange),
        worlds_(participant_, dds::kWorldModel),
        status_(participant_, dds::kStatus) {
    loop_.on(worlds_, [this](msg::WorldModel& m) {
      received_[{m.segment_id(), m.phase()}] = dds::from_msg(m);
    });
    loop_.on(status_, [this](msg::ServiceStatus& s) {
      if (s.service() == "recognizer") {
        last_status_ = s;
      }
    });
  }

  std::optional<WorldModel> wait_for(std::uint64_t segment, msg::WorldPhase phase,
                                     std::chrono::seconds timeout = 60s) {
    loop_.run_until([&] { return received_.count({segment, phase}) != 0; }, timeout);
    const auto it = received_.find({segment, phase});
    return it == received_.end() ? std::nullopt : std::optional<WorldModel>(it->second);
  }

  bool wait_for_dropped(std::uint64_t n) {
    return loop_.run_until([&] { return last_status_ && last_status_->dropped_invalid() >= n; },
                           30s);
  }

  void expect_pose(const WorldModel& world, const std::string& id, const Pose& X_true) {
    const ObjectInstance* o = world.find(id);
    ASSERT_NE(o, nullptr) << id;
    const PoseError e = pose_error(X_true, o->X_WO, models().get(o->model_id).symmetries);
    EXPECT_LT(e.translation_m, 0.003) << id;
    EXPECT_LT(e.rotation_rad, 2.0 * M_PI / 180.0) << id;
    EXPECT_TRUE(o->observed) << id;
    EXPECT_GT(o->fit_rms_m, 0.0) << id;
    EXPECT_LT(o->fit_rms_m, 0.004) << id;
    EXPECT_GT(o->fit_inlier_ratio, 0.8) << id;
    EXPECT_LE(o->fit_inlier_ratio, 1.0) << id;
  }

  dds::Participant participant_;
  dds::Loop loop_;
  dds::Writer<msg::RangeImage> writer_;
  dds::Reader<msg::WorldModel> worlds_;
  dds::Reader<msg::ServiceStatus> status_;
  std::map<std::pair<std::uint64_t, msg::WorldPhase>, WorldModel> received_;
  std::optional<msg::ServiceStatus> last_status_;
};

TEST_P(RecognizerContractTest, RecognizesTasksAndSurvivesBadCaptures) {
  const std::string impl = GetParam();
  testing::Process recognizer(
      {testing::bin_dir() + "/apo-recognizer-" + impl, "--config",
       (source_dir() / "services/recognizer/config" / ("recognizer_" + impl + ".json")).string()},
      {{"APO_DOMAIN_ID", std::to_string(testing::test_domain())}});
  // Preparing the fitter (training a detector) may take a while before the reader exists.
  ASSERT_TRUE(writer_.wait_for_readers(1, 120s)) << recognizer.stderr_text();

  const WorldModel scene0 = initial_world_model(workcell());
  const Pose X_castle = make_pose_rpy({0.01, -0.02, 0.04}, 0.0, 0.0, 0.35);
  const WorldModel scene1 = moved(scene0, "castle-1", X_castle);
  const Pose X_block = make_pose_rpy({0.03, -0.02, 0.10}, 0.0, 0.0, 0.35);
  const WorldModel scene2 = moved(scene1, "block-1", X_block);

  writer_.write(capture(scene0, 1, msg::CAPTURE_INITIAL, 0, 1));
  const std::optional<WorldModel> pre1 = wait_for(1, msg::WORLD_PRE);
  ASSERT_TRUE(pre1) << recognizer.stderr_text();
  EXPECT_FALSE(pre1->manipulated_instance_id);
  EXPECT_EQ(pre1->objects.size(), scene0.objects.size());
  EXPECT_TRUE(pre1->validate(models()).empty());

  writer_.write(capture(scene1, 2, msg::CAPTURE_POST_SEGMENT, 1, 2));
  const std::optional<WorldModel> post1 = wait_for(1, msg::WORLD_POST);
  ASSERT_TRUE(post1) << recognizer.stderr_text();
  EXPECT_EQ(post1->manipulated_instance_id, "castle-1");
  EXPECT_TRUE(post1->validate(models()).empty());
  expect_pose(*post1, "castle-1", X_castle);
  for (const ObjectInstance& o : post1->objects) {
    if (o.instance_id != "castle-1") {
      EXPECT_TRUE(o.X_WO.isApprox(scene0.find(o.instance_id)->X_WO, 1e-9)) << o.instance_id;
      EXPECT_FALSE(o.observed) << o.instance_id;
    }
  }

  // Bad captures: dropped, counted, no world model, the process keeps running.
  msg::RangeImage short_data = capture(scene2, 3, msg::CAPTURE_POST_SEGMENT, 2, 3);
  short_data.depth_m().resize(short_data.depth_m().size() - 640);
  writer_.write(short_data);
  msg::RangeImage all_nan = capture(scene2, 3, msg::CAPTURE_POST_SEGMENT, 2, 4);
  std::fill(all_nan.depth_m().begin(), all_nan.depth_m().end(),
            std::numeric_limits<float>::quiet_NaN());
  writer_.write(all_nan);
  msg::RangeImage no_segment = capture(scene2, 3, msg::CAPTURE_POST_SEGMENT, 0, 5);
  writer_.write(no_segment);
  ASSERT_TRUE(wait_for_dropped(3)) << recognizer.stderr_text();
  EXPECT_FALSE(recognizer.wait(0ms)) << "the recognizer exited:\n" << recognizer.stderr_text();
  EXPECT_EQ(received_.count({2, msg::WORLD_POST}), 0U);

  writer_.write(capture(scene2, 6, msg::CAPTURE_POST_SEGMENT, 2, 6));
  const std::optional<WorldModel> post2 = wait_for(2, msg::WORLD_POST);
  ASSERT_TRUE(post2) << recognizer.stderr_text();
  EXPECT_EQ(post2->manipulated_instance_id, "block-1");
  expect_pose(*post2, "block-1", X_block);
  const std::optional<WorldModel> pre2 = wait_for(2, msg::WORLD_PRE);
  ASSERT_TRUE(pre2);
  EXPECT_FALSE(pre2->manipulated_instance_id);
  EXPECT_TRUE(pre2->find("castle-1")->X_WO.isApprox(post1->find("castle-1")->X_WO, 1e-6));
  EXPECT_TRUE(post2->find("castle-1")->X_WO.isApprox(post1->find("castle-1")->X_WO, 1e-6));

  recognizer.signal(SIGTERM);
  EXPECT_EQ(recognizer.wait(20s), 0) << recognizer.stderr_text();
}

INSTANTIATE_TEST_SUITE_P(Implementations, RecognizerContractTest,
                         ::testing::ValuesIn(implementations()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

}  // namespace
}  // namespace apo
