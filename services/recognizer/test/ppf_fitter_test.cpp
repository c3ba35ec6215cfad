// The OpenCV PPF fitter on range images rendered by the simulator with its noise model, regions
// taken from the recognizer core's difference image as in the pipeline.

#include "apo/recognizer/ppf_fitter.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <iostream>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "apo/recognizer/difference.hpp"
#include "apo/recognizer/recognizer.hpp"
#include "scenes.hpp"

namespace apo::recognizer {
namespace {

using namespace testing;  // NOLINT(google-build-using-namespace): the test scenes
using ::testing::HasSubstr;

constexpr double kDegree = std::numbers::pi / 180.0;

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)))];
}

const std::vector<std::string>& movable_models() {
  static const std::vector<std::string> ids{"castle", "block", "stick"};
  return ids;
}

// One fitter for the whole test binary, trained on the movable models: training is the slow
// part.
PpfFitter& trained_fitter() {
  static PpfFitter fitter;
  static const bool prepared = [] {
    ModelLibrary movable;
    for (const std::string& id : movable_models()) {
      movable.add(models().get(id), id);
    }
    fitter.prepare(movable);
    return true;
  }();
  static_cast<void>(prepared);
  return fitter;
}

// A task seen by the range finder: its captures, the appeared region and the fit context.
struct Task {
  DepthImage pre;
  DepthImage post;
  WorldModel pre_world;
  Region region;

  FitContext context() const {
    FitContext c;
    c.pre = &pre;
    c.post = &post;
    c.pre_world = &pre_world;
    return c;
  }
};

// `instance_id` moved from pre_world to X_WO; the region as the recognizer core cuts it.
Task make_task(const WorldModel& pre_world, const std::string& instance_id, const Pose& X_WO,
               std::uint64_t seed) {
  Task t;
  t.pre_world = pre_world;
  t.pre = capture(pre_world, paper_workcell(), 2 * seed);
  t.post = capture(moved(pre_world, instance_id, X_WO), paper_workcell(), 2 * seed + 1);
  const RecognizerConfig config;
  const ChangeMask mask = change_mask(t.pre, t.post, config.noise, config.difference);
  std::vector<Region> appeared;
  for (Region& r : extract_regions(mask, t.pre, t.post, config.noise, config.difference)) {
    if (r.kind == Region::Kind::kAppeared) {
      appeared.push_back(std::move(r));
    }
  }
  if (!appeared.empty()) {
    t.region = merge_appeared(appeared, 0.15);
  }
  return t;
}

// Resting on the work table on one of the faces of its bounding box, turned by a random yaw,
// somewhere in the sensor's view. The castle does not stand on an end: from overhead it then
// shows a plain 6 x 8 cm rectangle whichever way its merlons point.
Pose resting_placement(const ObjectModel& model, std::mt19937_64& rng) {
  static const std::vector<Eigen::Vector3d> down{{0, 0, -1}, {0, 0, 1}, {0, 1, 0},
                                                 {0, -1, 0}, {1, 0, 0}, {-1, 0, 0}};
  const std::size_t faces = model.id == "castle" ? 4 : 6;
  std::uniform_int_distribution<std::size_t> face(0, faces - 1);
  std::uniform_real_distribution<double> yaw(-std::numbers::pi, std::numbers::pi);
  std::uniform_real_distribution<double> x(-0.15, 0.15);
  std::uniform_real_distribution<double> y(-0.1, 0.1);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      Eigen::Quaterniond::FromTwoVectors(down[face(rng)], -Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  double z_min = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& v : model.shape.vertices_O) {
    z_min = std::min(z_min, (R * v).z());
  }
  Pose X = Pose::Identity();
  X.linear() = R;
  X.translation() = Eigen::Vector3d(x(rng), y(rng), -z_min);
  return X;
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(PpfParams, EmptyObjectGivesTheDefaults) {
  const PpfParams p = ppf_params_from_json(nlohmann::json::object(), "test");
  const PpfParams defaults;
  EXPECT_EQ(p.num_angles, defaults.num_angles);
  EXPECT_EQ(p.max_refined, defaults.max_refined);
  EXPECT_EQ(p.pair_distance_step_m, defaults.pair_distance_step_m);
}

TEST(PpfParams, ShippedConfigParses) {
  const nlohmann::json config =
      load_json_file(source_dir() / "services" / "recognizer" / "config" / "recognizer_ppf.json");
  ASSERT_TRUE(config.contains("fitter"));
  const PpfParams p = ppf_params_from_json(config.at("fitter"), "recognizer_ppf.json");
  EXPECT_EQ(p.max_train_points, PpfParams{}.max_train_points);
}

TEST(PpfParams, UnknownKeyIsAnErrorNamingIt) {
  try {
    ppf_params_from_json({{"num_angle", 30}}, "recognizer_ppf.json");
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_THAT(e.what(), HasSubstr("num_angle"));
    EXPECT_THAT(e.what(), HasSubstr("recognizer_ppf.json"));
  }
}

TEST(PpfParams, ValuesOutOfRangeAreErrorsNamingTheKey) {
  const std::vector<std::pair<nlohmann::json, std::string>> bad{
      {{{"num_angles", 2}}, "num_angles"},
      {{{"scene_sample_step_m", -0.001}}, "scene_sample_step_m"},
      {{{"accept_fraction", 1.5}}, "accept_fraction"},
      {{{"max_vote_points", 50}, {"min_vote_points", 60}}, "min_vote_points"},
      {{{"icp_iterations", "many"}}, "icp_iterations"},
  };
  for (const auto& [json, key] : bad) {
    try {
      ppf_params_from_json(json, "test");
      ADD_FAILURE() << "no error for " << json.dump();
    } catch (const ParamError& e) {
      EXPECT_THAT(e.what(), HasSubstr(key)) << json.dump();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Model sampling and training

TEST(SampleSurface, SamplesLieOnTheirFacesWithOutwardNormals) {
  for (const std::string& id : movable_models()) {
    const Polyhedron& shape = models().get(id).shape;
    const SurfaceSamples s = sample_surface(shape, 0.004);
    ASSERT_EQ(s.points_O.size(), s.normals_O.size());
    ASSERT_EQ(s.points_O.size(), s.faces.size());
    double area = 0.0;
    for (int f = 0; f < static_cast<int>(shape.faces.size()); ++f) {
      area += shape.face_area(f);
    }
    // One sample per grid cell: about area / step^2 (cells along edges may fall out).
    EXPECT_NEAR(static_cast<double>(s.points_O.size()), area / (0.004 * 0.004),
                0.2 * area / (0.004 * 0.004))
        << id;
    for (std::size_t i = 0; i < s.points_O.size(); ++i) {
      const Face& face = shape.faces[static_cast<std::size_t>(s.faces[i])];
      EXPECT_NEAR(face.normal_O.dot(s.points_O[i]), face.offset_m, 1e-12) << id;
      EXPECT_NEAR((s.normals_O[i] - face.normal_O).norm(), 0.0, 1e-12) << id;
      // Just outside along the normal is outside the solid, just inside is inside.
      EXPECT_FALSE(shape.contains(s.points_O[i] + 1e-4 * s.normals_O[i])) << id;
      EXPECT_TRUE(shape.contains(s.points_O[i] - 1e-4 * s.normals_O[i])) << id;
    }
  }
}

TEST(SampleSurface, EdgeBandKeepsSamplesNearCreasesOnly) {
  // The block's top annulus is four trapezoids: their shared diagonals are seams, not creases,
  // so the middle of the annulus side (1 cm from both the outer and the hole's edge) is out.
  const Polyhedron& block = models().get("block").shape;
  const SurfaceSamples all = sample_surface(block, 0.002);
  const SurfaceSamples band = sample_surface(block, 0.002, 0.004);
  EXPECT_LT(band.points_O.size(), all.points_O.size());
  for (const Eigen::Vector3d& p : band.points_O) {
    // On the top face (z = 0.02), a point of the band lies within 4 mm of the outer square
    // (|x| or |y| = 0.03) or the hole (max(|x|, |y|) = 0.01 in its ring).
    if (std::abs(p.z() - 0.02) < 1e-9) {
      const double ring = std::max(std::abs(p.x()), std::abs(p.y()));
      EXPECT_TRUE(ring > 0.026 || ring < 0.014) << p.transpose();
    }
  }
  EXPECT_THROW(sample_surface(block, 0.0), std::invalid_argument);
}

TEST(PpfFitter, TrainsEveryModelOnABoundedCloud) {
  PpfFitter& fitter = trained_fitter();
  for (const std::string& id : movable_models()) {
    const auto info = fitter.training_info(id);
    ASSERT_TRUE(info) << id;
    EXPECT_GT(info->points, 100) << id;
    EXPECT_LE(info->points, fitter.params().max_train_points) << id;
    RecordProperty("train_points_" + id, info->points);
    RecordProperty("train_ms_" + id, static_cast<int>(info->time_s * 1e3));
  }
  EXPECT_FALSE(fitter.training_info("work_table"));
  RecordProperty("training_ms", static_cast<int>(fitter.training_time_s() * 1e3));
}

// ---------------------------------------------------------------------------------------------
// Fitting

// Every movable model in seeded resting placements: fitting each of the three models to the
// appeared region, the right one scores best and its pose (symmetry-aware) is within 3 mm and
// 4 degrees (the fitter alone, before the recognizer settles it onto the table); the medians
// are within 1 mm and 1.5 degrees.
TEST(PpfFitter, FitsTheRightModelAndPoseInSeededPlacements) {
  PpfFitter& fitter = trained_fitter();
  const WorldModel pre_world = initial_world_model(paper_workcell());
  std::vector<double> translation_m;
  std::vector<double> rotation_rad;
  std::vector<double> capture_s;
  for (const std::string& id : movable_models()) {
    const ObjectModel& model = models().get(id);
    std::mt19937_64 rng(20250 + id.size());
    for (int i = 0; i < 8; ++i) {
      const Pose X_WO = resting_placement(model, rng);
      const Task task = make_task(pre_world, id + "-1", X_WO, 100 * id.size() + i);
      ASSERT_GT(task.region.points_W.size(), 100u) << id << " " << i;
      const FitContext context = task.context();
      std::optional<FitResult> best;
      const double start = cpu_seconds();
      for (const std::string& candidate : movable_models()) {
        const auto fit = fitter.fit(task.region, models().get(candidate), context);
        if (fit && (!best || fit->score > best->score)) {
          best = fit;
        }
      }
      capture_s.push_back(cpu_seconds() - start);
      ASSERT_TRUE(best) << id << " " << i;
      EXPECT_EQ(best->model_id, id) << "placement " << i;
      if (best->model_id != id) {
        continue;
      }
      const PoseError e = symmetric_pose_error(model, X_WO, best->X_WO);
      EXPECT_LT(e.translation_m, 0.003) << id << " placement " << i;
      EXPECT_LT(e.rotation_rad, 4.0 * kDegree) << id << " placement " << i;
      EXPECT_GT(best->inlier_ratio, 0.6) << id << " placement " << i;
      EXPECT_LT(best->rms_m, 0.003) << id << " placement " << i;
      translation_m.push_back(e.translation_m);
      rotation_rad.push_back(e.rotation_rad);
    }
  }
  ASSERT_FALSE(translation_m.empty());
  EXPECT_LT(quantile(translation_m, 0.5), 0.001);
  EXPECT_LT(quantile(rotation_rad, 0.5), 1.5 * kDegree);
  std::ostringstream summary;
  summary << "fitter only, " << translation_m.size() << " placements: translation median "
          << 1e3 * quantile(translation_m, 0.5) << " mm, p95 "
          << 1e3 * quantile(translation_m, 0.95) << " mm; rotation median "
          << quantile(rotation_rad, 0.5) / kDegree << " deg, p95 "
          << quantile(rotation_rad, 0.95) / kDegree << " deg; CPU per capture (3 models) median "
          << 1e3 * quantile(capture_s, 0.5) << " ms, max " << 1e3 * quantile(capture_s, 1.0)
          << " ms";
  RecordProperty("summary", summary.str());
  std::cout << summary.str() << "\n";
}

// The paper's demonstration through the recognizer core with this fitter: the castle onto the
// table, the block onto the castle, the stick into the block's hole (standing on the crenel
// floor). Each task's manipulated object and its pose, after settling, within 2 mm and 1 degree.
TEST(PpfFitter, RecognizesThePaperDemonstration) {
  PpfFitter& fitter = trained_fitter();
  Recognizer recognizer(models(), paper_workcell(), fitter, {});
  const std::vector<std::pair<std::string, Pose>> tasks{
      {"castle-1", at(0.0, 0.0, 0.04)},
      {"block-1", at(0.02, 0.0, 0.1)},
      {"stick-1", at(0.02, 0.0, 0.11)},
  };
  WorldModel world = initial_world_model(paper_workcell());
  std::uint64_t segment = 1;
  for (const auto& [instance_id, X_WO] : tasks) {
    const WorldModel post_world = moved(world, instance_id, X_WO);
    const Recognition r =
        recognizer.recognize(segment, capture(world, paper_workcell(), 10 * segment),
                             capture(post_world, paper_workcell(), 10 * segment + 1), world);
    ASSERT_TRUE(r.post) << instance_id << ": " << r.error;
    EXPECT_EQ(r.instance_id, instance_id);
    const ObjectModel& model = models().get(post_world.find(instance_id)->model_id);
    const PoseError e = symmetric_pose_error(model, X_WO, r.post->find(instance_id)->X_WO);
    EXPECT_LT(e.translation_m, 0.002) << instance_id;
    EXPECT_LT(e.rotation_rad, 1.0 * kDegree) << instance_id;
    world = *r.post;
    world.segment_id = ++segment;
    world.phase = WorldPhase::kPre;
    world.manipulated_instance_id.reset();
  }
}

TEST(PpfFitter, IsDeterministicWhateverOpenCvsThreadCount) {
  PpfFitter& fitter = trained_fitter();
  const ObjectModel& castle = models().get("castle");
  const Task task =
      make_task(initial_world_model(paper_workcell()), "castle-1", at(0.05, -0.03, 0.04, 0.8), 7);
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const auto a = fitter.fit(task.region, castle, task.context());
  cv::setNumThreads(threads);
  const auto b = fitter.fit(task.region, castle, task.context());
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->X_WO.matrix(), b->X_WO.matrix());
  EXPECT_EQ(a->score, b->score);
}

TEST(PpfFitter, TrainsAModelOnFirstUseWhenNotPrepared) {
  PpfFitter fitter;
  const ObjectModel& stick = models().get("stick");
  EXPECT_FALSE(fitter.training_info("stick"));
  const Pose X_WO = make_pose_rpy({0.05, 0.02, 0.0098}, std::numbers::pi / 2, 0.0, 0.3);
  const Task task = make_task(initial_world_model(paper_workcell()), "stick-1", X_WO, 9);
  const auto fit = fitter.fit(task.region, stick, task.context());
  ASSERT_TRUE(fit);
  EXPECT_TRUE(fitter.training_info("stick"));
  const PoseError e = symmetric_pose_error(stick, X_WO, fit->X_WO);
  EXPECT_LT(e.translation_m, 0.003);
  EXPECT_LT(e.rotation_rad, 4.0 * kDegree);
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(PpfFitter, InconsistentInputIsAnError) {
  PpfFitter& fitter = trained_fitter();
  const Task task =
      make_task(initial_world_model(paper_workcell()), "block-1", at(0.0, 0.05, 0.02, 0.3), 11);
  const ObjectModel& block = models().get("block");
  FitContext no_post = task.context();
  no_post.post = nullptr;
  EXPECT_THROW(fitter.fit(task.region, block, no_post), std::invalid_argument);
  Region fewer_normals = task.region;
  fewer_normals.normals_W.pop_back();
  EXPECT_THROW(fitter.fit(fewer_normals, block, task.context()), std::invalid_argument);
  DepthImage truncated = task.post;
  truncated.depth_m.resize(100);
  FitContext bad_post = task.context();
  bad_post.post = &truncated;
  EXPECT_THROW(fitter.fit(task.region, block, bad_post), std::invalid_argument);
}

TEST(PpfFitter, NoAnswerForTooFewPointsOrARegionWiderThanTheModel) {
  PpfFitter& fitter = trained_fitter();
  const Task task =
      make_task(initial_world_model(paper_workcell()), "castle-1", at(0.0, 0.0, 0.04, 0.1), 13);
  Region tiny = task.region;
  tiny.points_W.resize(5);
  tiny.normals_W.resize(5);
  tiny.pixels.resize(5);
  EXPECT_FALSE(fitter.fit(tiny, models().get("castle"), task.context()));
  // The castle's region (10 x 6 cm from above) is wider than the block's diagonal allows.
  EXPECT_FALSE(fitter.fit(task.region, models().get("block"), task.context()));
}

TEST(PpfFitter, IgnoresNonFinitePoints) {
  PpfFitter& fitter = trained_fitter();
  const Pose X_WO = at(-0.05, 0.04, 0.02, 1.1);
  Task task = make_task(initial_world_model(paper_workcell()), "block-1", X_WO, 15);
  for (std::size_t i = 0; i < task.region.points_W.size(); i += 50) {
    task.region.points_W[i] = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  }
  const ObjectModel& block = models().get("block");
  const auto fit = fitter.fit(task.region, block, task.context());
  ASSERT_TRUE(fit);
  ASSERT_TRUE(fit->X_WO.matrix().allFinite());
  const PoseError e = symmetric_pose_error(block, X_WO, fit->X_WO);
  EXPECT_LT(e.translation_m, 0.003);
  EXPECT_LT(e.rotation_rad, 4.0 * kDegree);
}

}  // namespace
}  // namespace apo::recognizer
