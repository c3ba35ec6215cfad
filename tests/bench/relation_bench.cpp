// Assembly-relation classification from contact normals (services/relation_classifier) against a
// naive baseline in the same run. Target: at most 2 us median for up to 8 normals.
//
// Baseline: brute-force sampling of the Gaussian sphere. It tests every one of kSamples nearly
// uniform directions against all constraints, collects the admissible and the maintaining
// samples, and reads dim span(C) and dim L off the second moments of those two sample sets.
// It needs a dense sampling because the lower-dimensional regions (poles, rays) are only the
// tolerance-wide caps around them.
//
// Recorded on the 2-core build machine (shared, load ~2.5), RelWithDebInfo, 5 repetitions,
// medians: classify 0.21-0.57 us per configuration (1-8 normals), 0.41 us over the mix;
// baseline 55-216 us; the baseline agrees with classify on every configuration.

#include <array>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <benchmark/benchmark.h>

#include "apo/relation_classifier/relation.hpp"

namespace {

using apo::relation_classifier::ClassifierParams;
using apo::relation_classifier::classify;
using apo::relation_classifier::Relation;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Normals = std::vector<Vector3d>;

constexpr double kPi = 3.14159265358979323846;
constexpr int kSamples = 20000;
constexpr unsigned kSeed = 19940601;
// A sample set spans a dimension when its mean second moment along it exceeds this; tolerance
// bands (about sin^2(3 deg) / 3) stay far below, genuine extents (>= 0.1) far above.
constexpr double kMomentThreshold = 0.01;

struct Config {
  std::string name;
  Normals normals;
};

// The paper's configurations (Sec. III-B) and variants padded with repeated patches, each in a
// random orientation so nothing is axis-aligned: 1 to 8 normals, every relation.
std::vector<Config> configs() {
  const Vector3d x = Vector3d::UnitX();
  const Vector3d y = Vector3d::UnitY();
  const Vector3d z = Vector3d::UnitZ();
  std::vector<Config> raw = {
      {"A_1", {z}},
      {"A_4", {z, z, z, z}},
      {"B_2", {y, -y}},
      {"C_2", {z, y}},
      {"C_3_fig5b", {z, (y + z).normalized(), y}},
      {"D_3", {z, y, -y}},
      {"D_6", {z, y, -y, z, y, -y}},
      {"E_4", {x, -x, y, -y}},
      {"E_8", {x, -x, y, -y, x, -x, y, -y}},
      {"F_3", {x, y, z}},
      {"F_4_fig7a", {x, y, z, Vector3d(1, 1, -1).normalized()}},
      {"F_4_fig6", {x, y, z, Vector3d(1, 1, 1).normalized()}},
      {"G_4", {z, y, -y, -x}},
      {"G_8", {z, y, -y, -x, z, y, -y, -x}},
      {"H_5", {x, -x, y, -y, z}},
      {"H_8", {x, -x, y, -y, z, z, x, -y}},
      {"I_4_fig6", {x, y, z, Vector3d(-1, -1, -1).normalized()}},
      {"I_6", {x, -x, y, -y, z, -z}},
      {"I_8", {x, -x, y, -y, z, -z, x, z}},
  };
  std::mt19937 rng(kSeed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  for (Config& config : raw) {
    const Matrix3d rotation =
        Eigen::Quaterniond(gauss(rng), gauss(rng), gauss(rng), gauss(rng)).normalized().matrix();
    for (Vector3d& n : config.normals) {
      n = rotation * n;
    }
  }
  return raw;
}

const std::vector<Config>& all_configs() {
  static const std::vector<Config> list = configs();
  return list;
}

// Fibonacci lattice on the unit sphere.
const std::vector<Vector3d>& sphere_samples() {
  static const std::vector<Vector3d> samples = [] {
    std::vector<Vector3d> points;
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < kSamples; ++i) {
      const double z = 1.0 - (2.0 * i + 1.0) / kSamples;
      const double r = std::sqrt(1.0 - z * z);
      points.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return points;
  }();
  return samples;
}

int moment_rank(const Matrix3d& moments, int count) {
  if (count == 0) {
    return 0;
  }
  Eigen::SelfAdjointEigenSolver<Matrix3d> solver;
  solver.computeDirect(moments / count, Eigen::EigenvaluesOnly);
  int rank = 0;
  for (int i = 0; i < 3; ++i) {
    rank += solver.eigenvalues()(i) > kMomentThreshold ? 1 : 0;
  }
  return rank;
}

Relation baseline_classify(const Normals& normals) {
  const double slack = std::sin(ClassifierParams{}.angle_tolerance_rad);
  Matrix3d admissible = Matrix3d::Zero();
  Matrix3d maintaining = Matrix3d::Zero();
  int admissible_count = 0;
  int maintaining_count = 0;
  for (const Vector3d& d : sphere_samples()) {
    bool inside = true;
    bool on_all = true;
    for (const Vector3d& n : normals) {
      const double c = n.dot(d);
      inside = inside && c >= -slack;
      on_all = on_all && std::abs(c) <= slack;
    }
    if (inside) {
      admissible.noalias() += d * d.transpose();
      ++admissible_count;
    }
    if (on_all) {
      maintaining.noalias() += d * d.transpose();
      ++maintaining_count;
    }
  }
  // A tolerance cap around a single ray is "rank 1": its moment matrix is ~ r r^T.
  const int cone_dim = moment_rank(admissible, admissible_count);
  const int lineality_dim = moment_rank(maintaining, maintaining_count);
  constexpr std::array<std::array<Relation, 4>, 4> kTable = {{
      {Relation::kI, Relation::kH, Relation::kG, Relation::kF},
      {Relation::kI, Relation::kE, Relation::kD, Relation::kC},
      {Relation::kI, Relation::kE, Relation::kB, Relation::kA},
      {Relation::kI, Relation::kE, Relation::kB, Relation::kS},
  }};
  return kTable[static_cast<std::size_t>(lineality_dim)][static_cast<std::size_t>(cone_dim)];
}

void bm_classify(benchmark::State& state) {
  const Config& config = all_configs()[static_cast<std::size_t>(state.range(0))];
  state.SetLabel(config.name);
  for (auto _ : state) {
    auto result = classify(config.normals);
    benchmark::DoNotOptimize(result);
  }
}

void bm_sampling_baseline(benchmark::State& state) {
  const Config& config = all_configs()[static_cast<std::size_t>(state.range(0))];
  state.SetLabel(config.name);
  const bool agrees = baseline_classify(config.normals) == classify(config.normals).relation;
  for (auto _ : state) {
    auto relation = baseline_classify(config.normals);
    benchmark::DoNotOptimize(relation);
  }
  state.counters["agrees"] = agrees ? 1.0 : 0.0;
}

// All configurations round robin: the mean cost over the mix.
void bm_classify_mix(benchmark::State& state) {
  const std::vector<Config>& all = all_configs();
  std::size_t i = 0;
  for (auto _ : state) {
    auto result = classify(all[i].normals);
    benchmark::DoNotOptimize(result);
    i = (i + 1) % all.size();
  }
}

void config_args(benchmark::internal::Benchmark* bench) {
  for (std::size_t i = 0; i < all_configs().size(); ++i) {
    bench->Arg(static_cast<std::int64_t>(i));
  }
}

BENCHMARK(bm_classify)->Apply(config_args);
BENCHMARK(bm_sampling_baseline)->Apply(config_args)->Unit(benchmark::kMicrosecond);
BENCHMARK(bm_classify_mix);

}  // namespace

BENCHMARK_MAIN();
