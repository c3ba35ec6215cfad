// Recognition benchmark (issue 4, §IV-B): seeded random placements of every movable model of the
// paper's workcell on the work table, captured by the simulated range finder with its noise
// model (pre: the empty table, post: with the object), recognized among all movable models by
// every implementation in the same run:
//   pcl-faces      the default recognizer (apo-recognizer-pcl: face hypotheses + ICP)
//   ppf            OpenCV surface_matching PPF (apo-recognizer-ppf), when built
//   fpfh-scp-icp   baseline: PCL FPFH features + SampleConsensusPrerejective + ICP
// Each fitter runs inside the same Recognizer (difference image, candidates, score_pose,
// settling), so only the pose fitting differs. Reported per implementation and model: right-model
// rate, symmetry-aware pose error (median, 95th percentile) after settling and as fitted, and the
// time per capture (recognize(), all candidate models; wall and thread CPU time, since the machine
// may be shared). Targets: right model >= 99 %, median
// <= 1 mm and 0.5 deg, p95 <= 3 mm and 2 deg, <= 150 ms per capture.
//
// Placements: the object rests on one of its stable faces (a facet of its convex hull over which
// its centroid lies), with a uniform random yaw, anywhere on the table with the whole object in
// the sensor's view. The castle standing on an end is left out: from the sensor overhead it shows
// a plain 6 x 8 cm rectangle, the same for either end, so no recognizer can tell the two poses
// apart (they differ by a half turn that is not a symmetry of the castle).
//
//   recognition_bench [--placements N] [--seed S] [--no-baseline]

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

// GCC 12 reports a false -Warray-bounds inside Eigen::umeyama (SSE loads of a 3-vector), which
// PCL's SVD transformation estimation instantiates here.
#pragma GCC diagnostic ignored "-Warray-bounds"
#include <pcl/features/fpfh.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/sample_consensus_prerejective.h>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/recognizer/pcl_fitter.hpp"
#include "apo/recognizer/recognizer.hpp"
#include "apo/sensor_sim/range_renderer.hpp"
#include "apo/sensor_sim/scene.hpp"
#ifdef APO_BENCH_HAVE_PPF
#include "apo/recognizer/ppf_fitter.hpp"
#endif

namespace apo::recognizer {
namespace {

constexpr double kPi = 3.14159265358979323846;

// --- The baseline fitter: FPFH + SampleConsensusPrerejective + ICP ----------------------------

using PointN = pcl::PointNormal;
using CloudN = pcl::PointCloud<PointN>;
using Features = pcl::PointCloud<pcl::FPFHSignature33>;

// Points on the model's faces on a square grid of `step` (inside each face polygon), with the
// face normals.
CloudN::Ptr sample_model(const ObjectModel& model, double step) {
  CloudN::Ptr cloud(new CloudN);
  const Polyhedron& shape = model.shape;
  for (std::size_t f = 0; f < shape.faces.size(); ++f) {
    const Face& face = shape.faces[f];
    const Eigen::Vector3d n = face.normal_O;
    const Eigen::Vector3d a =
        (std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
            .cross(n)
            .normalized();
    const Eigen::Vector3d b = n.cross(a);
    std::vector<Eigen::Vector2d> poly;
    for (const int v : face.loop) {
      const Eigen::Vector3d& p = shape.vertices_O[static_cast<std::size_t>(v)];
      poly.emplace_back(p.dot(a), p.dot(b));
    }
    Eigen::Vector2d lo = poly[0];
    Eigen::Vector2d hi = poly[0];
    for (const Eigen::Vector2d& p : poly) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    for (double x = lo.x() + step / 2; x < hi.x(); x += step) {
      for (double y = lo.y() + step / 2; y < hi.y(); y += step) {
        bool in = false;
        for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
          if ((poly[i].y() > y) != (poly[j].y() > y) &&
              x < (poly[j].x() - poly[i].x()) * (y - poly[i].y()) / (poly[j].y() - poly[i].y()) +
                      poly[i].x()) {
            in = !in;
          }
        }
        if (!in) {
          continue;
        }
        const Eigen::Vector3d p = x * a + y * b + face.offset_m * n;
        PointN q;
        q.x = static_cast<float>(p.x());
        q.y = static_cast<float>(p.y());
        q.z = static_cast<float>(p.z());
        q.normal_x = static_cast<float>(n.x());
        q.normal_y = static_cast<float>(n.y());
        q.normal_z = static_cast<float>(n.z());
        cloud->push_back(q);
      }
    }
  }
  return cloud;
}

Features::Ptr fpfh(const CloudN::Ptr& cloud, double radius) {
  pcl::FPFHEstimation<PointN, PointN, pcl::FPFHSignature33> est;
  est.setInputCloud(cloud);
  est.setInputNormals(cloud);
  est.setRadiusSearch(radius);
  Features::Ptr features(new Features);
  est.compute(*features);
  return features;
}

class FpfhBaselineFitter : public Fitter {
 public:
  std::string name() const override { return "fpfh-scp-icp"; }

  void prepare(const ModelLibrary& models) override {
    for (const std::string& id : models.ids()) {
      model(models.get(id));
    }
  }

  std::optional<FitResult> fit(const Region& region, const ObjectModel& m,
                               const FitContext& context) override {
    const Entry& e = model(m);
    CloudN::Ptr scene_raw(new CloudN);
    for (std::size_t i = 0; i < region.points_W.size(); ++i) {
      if (region.normals_W[i].isZero()) {
        continue;
      }
      PointN q;
      q.x = static_cast<float>(region.points_W[i].x());
      q.y = static_cast<float>(region.points_W[i].y());
      q.z = static_cast<float>(region.points_W[i].z());
      q.normal_x = static_cast<float>(region.normals_W[i].x());
      q.normal_y = static_cast<float>(region.normals_W[i].y());
      q.normal_z = static_cast<float>(region.normals_W[i].z());
      scene_raw->push_back(q);
    }
    if (scene_raw->size() < 10) {
      return std::nullopt;
    }
    CloudN::Ptr scene(new CloudN);
    pcl::VoxelGrid<PointN> grid;
    grid.setLeafSize(kLeaf, kLeaf, kLeaf);
    grid.setInputCloud(scene_raw);
    grid.filter(*scene);
    const Features::Ptr scene_features = fpfh(scene, kFeatureRadius);

    // SampleConsensusPrerejective draws with rand(): seeded for reproducibility.
    std::srand(static_cast<unsigned>(context.seed * 7919 + 17));
    pcl::SampleConsensusPrerejective<PointN, PointN, pcl::FPFHSignature33> align;
    align.setInputSource(e.cloud);
    align.setSourceFeatures(e.features);
    align.setInputTarget(scene);
    align.setTargetFeatures(scene_features);
    align.setMaximumIterations(20000);
    align.setNumberOfSamples(3);
    align.setCorrespondenceRandomness(5);
    align.setSimilarityThreshold(0.85F);
    align.setMaxCorrespondenceDistance(2.5 * kLeaf);
    align.setInlierFraction(0.1F);
    CloudN aligned;
    align.align(aligned);
    if (!align.hasConverged()) {
      return std::nullopt;
    }
    // Point-to-point ICP with both convergence thresholds set (perception.md: PCL 1.13 derives
    // an unsafe rotation threshold from the translation one otherwise).
    pcl::IterativeClosestPoint<PointN, PointN> icp;
    icp.setInputSource(e.cloud);
    icp.setInputTarget(scene);
    icp.setMaxCorrespondenceDistance(0.005);
    icp.setMaximumIterations(50);
    icp.setTransformationEpsilon(1e-10);
    icp.setTransformationRotationEpsilon(std::cos(1e-4));
    icp.align(aligned, align.getFinalTransformation());
    Pose X = Pose::Identity();
    const Eigen::Matrix4d T =
        (icp.hasConverged() ? icp.getFinalTransformation() : align.getFinalTransformation())
            .cast<double>();
    X.linear() = Eigen::Quaterniond(T.block<3, 3>(0, 0)).normalized().toRotationMatrix();
    X.translation() = T.block<3, 1>(0, 3);
    return score_pose(region, m, X, context);
  }

 private:
  static constexpr double kLeaf = 0.003;
  static constexpr double kFeatureRadius = 0.012;
  struct Entry {
    CloudN::Ptr cloud;
    Features::Ptr features;
  };
  const Entry& model(const ObjectModel& m) {
    auto it = entries_.find(m.id);
    if (it == entries_.end()) {
      Entry e;
      e.cloud = sample_model(m, kLeaf);
      e.features = fpfh(e.cloud, kFeatureRadius);
      it = entries_.emplace(m.id, std::move(e)).first;
    }
    return it->second;
  }
  std::map<std::string, Entry> entries_;
};

// --- Placements ---------------------------------------------------------------------------------

// The orientations in which `model` rests stably on a horizontal plane: for each facet of its
// convex hull over which its centroid lies (2 mm inside), the rotation turning the facet's
// normal to -z and the z of the frame origin above the plane.
struct Rest {
  Eigen::Matrix3d R;
  double height_m;
  std::string face;
};

std::vector<Rest> resting_orientations(const ObjectModel& model) {
  std::vector<Rest> rests;
  const ConvexHull hull = convex_hull(model.shape.vertices_O, 1e-7);
  const Eigen::Vector3d c = model.shape.centroid();
  for (const HullFacet& f : hull.facets) {
    const Eigen::Matrix3d R =
        Eigen::Quaterniond::FromTwoVectors(f.normal, -Eigen::Vector3d::UnitZ()).toRotationMatrix();
    // The centroid's projection inside the facet (2D, in the rotated frame).
    std::vector<Eigen::Vector2d> poly;
    for (const int i : f.loop) {
      poly.push_back((R * model.shape.vertices_O[static_cast<std::size_t>(i)]).head<2>());
    }
    const Eigen::Vector2d p = (R * c).head<2>();
    bool inside = true;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - poly[i];
      const Eigen::Vector2d d = p - poly[i];
      // The loop is counter-clockwise seen from outside (from below once turned): clockwise
      // from above.
      const double cross = e.x() * d.y() - e.y() * d.x();
      inside = inside && cross < -0.002 * e.norm();
    }
    if (!inside) {
      continue;
    }
    // Which model face lies on the plane (for the report), and the ambiguous castle ends.
    std::string name;
    for (std::size_t i = 0; i < model.shape.faces.size(); ++i) {
      if (model.shape.faces[i].normal_O.dot(f.normal) > 1.0 - 1e-9 &&
          std::abs(model.shape.faces[i].offset_m - f.offset_m) < 1e-9) {
        name = model.shape.faces[i].name;
        break;
      }
    }
    if (model.id == "castle" && name.rfind("end_", 0) == 0) {
      continue;
    }
    rests.push_back({R, f.offset_m, name.empty() ? "hull" : name});
  }
  return rests;
}

struct Placement {
  std::string instance_id;
  std::string model_id;
  std::string rest;
  Pose X_WO;
};

std::vector<Placement> placements(const ModelLibrary& models, const WorldModel& world,
                                  int per_model, std::uint64_t seed) {
  std::vector<Placement> out;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> yaw(0.0, 2.0 * kPi);
  std::uniform_real_distribution<double> x(-0.18, 0.18);
  std::uniform_real_distribution<double> y(-0.12, 0.12);
  for (const char* id : {"castle-1", "block-1", "stick-1"}) {
    const ObjectInstance* o = world.find(id);
    const ObjectModel& model = models.get(o->model_id);
    const std::vector<Rest> rests = resting_orientations(model);
    std::uniform_int_distribution<std::size_t> pick(0, rests.size() - 1);
    for (int i = 0; i < per_model; ++i) {
      const Rest& r = rests[pick(rng)];
      Pose X = Pose::Identity();
      X.linear() = Eigen::AngleAxisd(yaw(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix() * r.R;
      X.translation() = Eigen::Vector3d(x(rng), y(rng), r.height_m);
      out.push_back({id, o->model_id, r.face, X});
    }
  }
  return out;
}

// --- Statistics
// -----------------------------------------------------------------------------------

double percentile(std::vector<double> v, double q) {
  if (v.empty()) {
    return std::nan("");
  }
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto i = static_cast<std::size_t>(pos);
  const double f = pos - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}

struct Stats {
  int n = 0;
  int right = 0;
  std::vector<double> t_mm, r_deg, t_fit_mm, r_fit_deg, ms, cpu_ms;
};

// CPU time of the calling thread [ms]: the machine is shared, so wall time alone overstates.
double thread_cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

void print_row(const char* impl, const std::string& what, const Stats& s) {
  std::printf(
      "%-13s %-8s %4d %6.1f%% | %5.2f %5.2f %5.2f %5.2f | %5.2f %5.2f %5.2f %5.2f | %6.1f %6.1f |"
      " %6.1f %6.1f\n",
      impl, what.c_str(), s.n, s.n > 0 ? 100.0 * s.right / s.n : 0.0, percentile(s.t_mm, 0.5),
      percentile(s.t_mm, 0.95), percentile(s.r_deg, 0.5), percentile(s.r_deg, 0.95),
      percentile(s.t_fit_mm, 0.5), percentile(s.t_fit_mm, 0.95), percentile(s.r_fit_deg, 0.5),
      percentile(s.r_fit_deg, 0.95), percentile(s.ms, 0.5), percentile(s.ms, 0.95),
      percentile(s.cpu_ms, 0.5), percentile(s.cpu_ms, 0.95));
}

std::filesystem::path source_dir() {
  const char* s = std::getenv("APO_SOURCE_DIR");
  return s != nullptr && *s != '\0' ? std::filesystem::path(s)
                                    : std::filesystem::path(APO_BENCH_SOURCE_DIR);
}

DepthImage to_depth(const sensor_sim::RangeImageData& r) {
  DepthImage d;
  d.intrinsics = r.intrinsics;
  d.X_WS = r.X_WS;
  d.min_depth_m = r.min_depth_m;
  d.max_depth_m = r.max_depth_m;
  d.depth_m = r.depth_m;
  return d;
}

int run(int argc, char** argv) {
  int per_model = 100;
  std::uint64_t seed = 2024;
  bool baseline = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--placements" && i + 1 < argc) {
      per_model = std::atoi(argv[++i]);
    } else if (a == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--no-baseline") {
      baseline = false;
    } else {
      std::fprintf(stderr, "usage: %s [--placements N] [--seed S] [--no-baseline]\n", argv[0]);
      return 2;
    }
  }
  const ModelLibrary models = ModelLibrary::load_directory(source_dir() / "deploy" / "models");
  const Workcell cell =
      Workcell::load(source_dir() / "deploy" / "workcells" / "paper.json", models);
  const WorldModel pre_world = initial_world_model(cell);

  struct Impl {
    std::unique_ptr<Fitter> fitter;
    std::unique_ptr<Recognizer> recognizer;
    std::map<std::string, Stats> stats;
  };
  std::vector<Impl> impls;
  impls.push_back({std::make_unique<PclFaceFitter>(), nullptr, {}});
#ifdef APO_BENCH_HAVE_PPF
  impls.push_back({std::make_unique<PpfFitter>(), nullptr, {}});
#endif
  if (baseline) {
    impls.push_back({std::make_unique<FpfhBaselineFitter>(), nullptr, {}});
  }
  for (Impl& impl : impls) {
    const auto t0 = std::chrono::steady_clock::now();
    impl.fitter->prepare(models);
    std::printf("prepared %s in %.1f s\n", impl.fitter->name().c_str(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    impl.recognizer = std::make_unique<Recognizer>(models, cell, *impl.fitter, RecognizerConfig{});
  }

  const std::vector<Placement> all = placements(models, pre_world, per_model, seed);
  const sensor_sim::Scene pre_scene = sensor_sim::Scene::from_world_model(pre_world, models);
  for (std::size_t k = 0; k < all.size(); ++k) {
    const Placement& p = all[k];
    WorldModel post_world = pre_world;
    post_world.find(p.instance_id)->X_WO = p.X_WO;
    const sensor_sim::Scene post_scene = sensor_sim::Scene::from_world_model(post_world, models);
    const DepthImage pre =
        to_depth(sensor_sim::render_range(pre_scene, cell.range_sensor, {}, seed + 2 * k));
    const DepthImage post =
        to_depth(sensor_sim::render_range(post_scene, cell.range_sensor, {}, seed + 2 * k + 1));
    for (Impl& impl : impls) {
      const auto t0 = std::chrono::steady_clock::now();
      const double cpu0 = thread_cpu_ms();
      const Recognition r = impl.recognizer->recognize(1 + k, pre, post, pre_world);
      const double cpu_ms = thread_cpu_ms() - cpu0;
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      for (const std::string& key : {p.model_id, std::string("all")}) {
        Stats& s = impl.stats[key];
        ++s.n;
        s.ms.push_back(ms);
        s.cpu_ms.push_back(cpu_ms);
        if (!r.post || r.instance_id != p.instance_id) {
          continue;
        }
        ++s.right;
        const ObjectModel& model = models.get(p.model_id);
        const PoseError e = symmetric_pose_error(model, p.X_WO, r.fit.X_WO);
        const PoseError ef = symmetric_pose_error(model, p.X_WO, r.X_WO_fitted);
        s.t_mm.push_back(e.translation_m * 1e3);
        s.r_deg.push_back(e.rotation_rad * 180.0 / kPi);
        s.t_fit_mm.push_back(ef.translation_m * 1e3);
        s.r_fit_deg.push_back(ef.rotation_rad * 180.0 / kPi);
      }
      if (std::getenv("APO_BENCH_VERBOSE") != nullptr) {
        const PoseError e =
            r.post ? symmetric_pose_error(models.get(p.model_id), p.X_WO, r.fit.X_WO) : PoseError{};
        std::printf("  %s #%zu %s on %s: %s %.2f mm %.2f deg %.1f ms %s\n",
                    impl.fitter->name().c_str(), k, p.model_id.c_str(), p.rest.c_str(),
                    r.post ? r.fit.model_id.c_str() : "-", e.translation_m * 1e3,
                    e.rotation_rad * 180 / kPi, ms, r.error.c_str());
      }
    }
  }
  std::printf(
      "\n%d seeded placements per model (seed %llu); pose errors of the right-model results\n"
      "                              | settled (published)     | as fitted (unsettled)   |"
      " wall ms       | CPU ms\n"
      "implementation model      n   right | t50mm t95mm r50deg r95deg | t50mm t95mm r50deg r95deg"
      " |  p50    p95   |  p50    p95\n",
      per_model, static_cast<unsigned long long>(seed));
  for (const Impl& impl : impls) {
    for (const char* key : {"castle", "block", "stick", "all"}) {
      const auto it = impl.stats.find(key);
      if (it != impl.stats.end()) {
        print_row(impl.fitter->name().c_str(), key, it->second);
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace apo::recognizer

int main(int argc, char** argv) { return apo::recognizer::run(argc, argv); }
