// Sensing benchmarks, each against its target and baseline in the same run, single-threaded
// (OpenCV's threads off):
//   segmenter core (motion measure + hysteresis) on 640 x 480 frames of the paper scenario with
//     the arm in view: target >= 10,000 frames/s and >= 50 x OpenCV's BackgroundSubtractorMOG2
//     (default parameters) on the same frames;
//   range image of the paper's final scene with the noise model: target <= 30 ms;
//   brightness frame (cached static layer + arm overlay + noise): target <= 5 ms; also the
//     static layer's full ray cast and a frame without the arm.
// A summary with the ratios and targets follows Google Benchmark's table.

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>
#include <opencv2/video/background_segm.hpp>

#include "apo/segmenter/segmenter.hpp"
#include "apo/sensor_sim/simulator.hpp"

namespace {

using apo::sensor_sim::Simulator;

std::string paper_scenario() {
  return std::string(APO_BENCH_SOURCE_DIR) + "/deploy/scenarios/paper.json";
}

Simulator& simulator() {
  static Simulator sim(apo::sensor_sim::load_scenario(paper_scenario()), {});
  return sim;
}

// 64 consecutive frames from the middle of the first task: the arm carries the castle in.
struct Frames {
  std::vector<cv::Mat> images;
  std::uint64_t first_index = 0;
};

const Frames& task_frames() {
  static const Frames frames = [] {
    Frames f;
    Simulator& sim = simulator();
    const auto truth = sim.ground_truth();
    f.first_index = truth.tasks[0].first_frame;
    for (std::uint64_t k = f.first_index; k < f.first_index + 64; ++k) {
      cv::Mat m(480, 640, CV_8UC1);
      sim.render_frame(k, m.data, m.step);
      f.images.push_back(m);
    }
    return f;
  }();
  return frames;
}

void bm_segmenter_core(benchmark::State& state) {
  const Frames& frames = task_frames();
  apo::segmenter::Segmenter segmenter;
  std::uint64_t k = 0;
  for (auto _ : state) {
    const cv::Mat& image = frames.images[k % frames.images.size()];
    auto result = segmenter.process({.index = k, .stamp_ns = k * 33'333'333ULL, .image = image});
    benchmark::DoNotOptimize(result);
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_segmenter_core)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void bm_mog2_baseline(benchmark::State& state) {
  const Frames& frames = task_frames();
  cv::Ptr<cv::BackgroundSubtractorMOG2> mog2 = cv::createBackgroundSubtractorMOG2();
  cv::Mat mask;
  std::size_t k = 0;
  for (auto _ : state) {
    mog2->apply(frames.images[k % frames.images.size()], mask);
    benchmark::DoNotOptimize(cv::countNonZero(mask));
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_mog2_baseline)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

void bm_range_image(benchmark::State& state) {
  Simulator& sim = simulator();
  const double t = sim.duration_s();
  std::uint64_t seed = 1;
  for (auto _ : state) {
    auto image = sim.capture_range(t, seed++);
    benchmark::DoNotOptimize(image.depth_m.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_range_image)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void bm_brightness_frame_with_arm(benchmark::State& state) {
  Simulator& sim = simulator();
  const std::uint64_t first = task_frames().first_index;
  std::vector<std::uint8_t> image(std::size_t{640} * 480);
  std::uint64_t k = 0;
  for (auto _ : state) {
    sim.render_frame(first + 10 + k % 40, image.data(), 640);
    benchmark::DoNotOptimize(image.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_brightness_frame_with_arm)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void bm_brightness_frame_quiet(benchmark::State& state) {
  Simulator& sim = simulator();
  std::vector<std::uint8_t> image(std::size_t{640} * 480);
  std::uint64_t k = 0;
  for (auto _ : state) {
    sim.render_frame(k % 60, image.data(), 640);  // before the first task
    benchmark::DoNotOptimize(image.data());
    ++k;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(bm_brightness_frame_quiet)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void bm_static_layer(benchmark::State& state) {
  Simulator& sim = simulator();
  const auto scene = apo::sensor_sim::Scene::from_world_model(sim.world_at(sim.duration_s()),
                                                              sim.scenario().models);
  for (auto _ : state) {
    auto layer = sim.camera().render_static(scene);
    benchmark::DoNotOptimize(layer.radiance.data());
  }
}
BENCHMARK(bm_static_layer)->Unit(benchmark::kMillisecond)->MinTime(2.0);

// Keeps each benchmark's mean CPU time per iteration [s] for the summary (CPU time: the machine
// may be shared, and the targets are per core).
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      // A single run, or the mean over repetitions (--benchmark_repetitions).
      const bool mean = run.run_type == Run::RT_Aggregate && run.aggregate_name == "mean";
      if ((run.run_type == Run::RT_Iteration || mean) && run.iterations > 0) {
        seconds_[run.run_name.function_name] =
            run.cpu_accumulated_time / static_cast<double>(run.iterations);
      }
    }
    ConsoleReporter::ReportRuns(runs);
  }
  double seconds(const std::string& name) const {
    const auto it = seconds_.find(name);
    return it == seconds_.end() ? 0.0 : it->second;
  }

 private:
  std::map<std::string, double> seconds_;
};

}  // namespace

int main(int argc, char** argv) {
  cv::setNumThreads(0);  // one core: no OpenCV worker threads, for ours and MOG2 alike
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) {
    return 1;
  }
  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  const double segmenter = reporter.seconds("bm_segmenter_core");
  const double mog2 = reporter.seconds("bm_mog2_baseline");
  const double range = reporter.seconds("bm_range_image");
  const double frame = reporter.seconds("bm_brightness_frame_with_arm");
  const auto verdict = [](bool ok) { return ok ? "ok" : "BELOW TARGET"; };
  std::printf("\nsummary (one thread, 640 x 480, CPU time):\n");
  if (segmenter > 0.0 && mog2 > 0.0) {
    std::printf("  segmenter core   %9.0f frames/s (target >= 10000)   %s\n", 1.0 / segmenter,
                verdict(1.0 / segmenter >= 10000.0));
    std::printf("  MOG2 baseline    %9.0f frames/s\n", 1.0 / mog2);
    std::printf("  ratio            %9.1f x (target >= 50)            %s\n", mog2 / segmenter,
                verdict(mog2 / segmenter >= 50.0));
  }
  if (range > 0.0) {
    std::printf("  range image      %9.2f ms (target <= 30)          %s\n", 1e3 * range,
                verdict(range <= 0.030));
  }
  if (frame > 0.0) {
    std::printf("  brightness frame %9.2f ms (target <= 5)           %s\n", 1e3 * frame,
                verdict(frame <= 0.005));
  }
  benchmark::Shutdown();
  return 0;
}
