// e2e_latency: from the last frame of a task to its published, verified execution result, over
// the real pipeline (issue 5's budget: at most 500 ms plus the segmenter's settle time).
//
// Runs `apo demo SCENARIO` (the sensor simulator and the five stages as processes) on a domain of
// its own and listens beside it: the wall time each camera frame arrives, and the wall time each
// execution result arrives. Per task, latency = result arrival - arrival of the task's last frame
// (the simulator's ground truth, from the demo's summary). The segmenter waits settle_time_s
// (its config) of quiet scene before it asks for the closing range capture, so that part of the
// latency is by design; the rest is capture, recognition, classification, planning, execution
// and verification.
//
//   e2e_latency [SCENARIO] [--runs N] [--time-scale X] [--recognizer pcl|ppf]

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "apo/dds/loop.hpp"
#include "apo/dds/participant.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/topics.hpp"
#include "process.hpp"

namespace apo {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

int domain() { return 1 + static_cast<int>(getpid() % 200); }

struct Options {
  std::string scenario = "paper";
  int runs = 3;
  double time_scale = 1.0;
  std::string recognizer = "pcl";
};

double settle_time_s() {
  const char* src = std::getenv("APO_SOURCE_DIR");
  const fs::path source =
      src != nullptr && *src != '\0' ? fs::path(src) : fs::path(APO_BENCH_SOURCE_DIR);
  std::ifstream in(source / "services" / "segmenter" / "config" / "segmenter.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  return j.value("settle_time_s", 0.5);
}

struct TaskLatency {
  std::uint64_t segment_id = 0;
  std::string object;
  bool verified = false;
  std::optional<double> latency_s;
};

// One run of the demo with this process listening; the per-task latencies, or nullopt if the
// demo failed to run.
std::optional<std::vector<TaskLatency>> run_once(const Options& o, int run) {
  const fs::path summary_file =
      fs::temp_directory_path() /
      ("apo-e2e-latency-" + std::to_string(getpid()) + "-" + std::to_string(run) + ".json");
  dds::Participant participant("e2e-latency", {.domain_id = domain()});
  dds::Loop loop(&participant.health());
  dds::Reader<msg::ExecutionResult> results(participant, dds::kExecutionResult);
  std::map<std::uint64_t, Clock::time_point> result_at;
  std::map<std::uint64_t, Clock::time_point> frame_at;
  loop.on(results,
          [&](msg::ExecutionResult& m) { result_at.try_emplace(m.segment_id(), Clock::now()); });

  char time_scale[32];
  std::snprintf(time_scale, sizeof(time_scale), "%g", o.time_scale);
  const char* bin = std::getenv("APO_BIN_DIR");
  const std::string apo = std::string(bin != nullptr ? bin : APO_BENCH_BIN_DIR) + "/apo";
  testing::Process demo({apo, "demo", o.scenario, "--domain", std::to_string(domain()), "--summary",
                         summary_file.string(), "--time-scale", time_scale, "--recognizer",
                         o.recognizer});
  // The camera reader joins once the pipeline is up: the simulator's clock starts with the first
  // camera reader, which must be the segmenter's.
  std::unique_ptr<dds::Reader<msg::Image>> frames;
  std::optional<int> status;
  loop.every(std::chrono::milliseconds(20), [&] {
    // (read_line needs a few ms: a timeout that truncates to 0 ms returns at once.)
    while (auto line = demo.read_line(std::chrono::milliseconds(5))) {
      if (!frames && line->find("pipeline up") != std::string::npos) {
        frames = std::make_unique<dds::Reader<msg::Image>>(participant, dds::kCameraImage);
        loop.on(*frames,
                [&](msg::Image& m) { frame_at.try_emplace(m.frame_index(), Clock::now()); });
      }
    }
    status = demo.wait(std::chrono::milliseconds(0));
  });
  loop.run_until([&] { return status.has_value(); }, std::chrono::seconds(600));
  if (!status) {
    std::fprintf(stderr, "e2e_latency: apo demo did not end\n");
    return std::nullopt;
  }
  std::ifstream in(summary_file);
  if (!in) {
    std::fprintf(stderr, "e2e_latency: apo demo wrote no summary (exit %d):\n%s\n", *status,
                 demo.stderr_text().c_str());
    return std::nullopt;
  }
  const nlohmann::json summary = nlohmann::json::parse(in);
  fs::remove(summary_file);
  const double period_s = 1.0 / (30.0 * o.time_scale);
  std::vector<TaskLatency> out;
  for (const auto& t : summary.at("tasks")) {
    TaskLatency l;
    l.segment_id = t.at("segment_id");
    l.object = t.at("instance_id");
    l.verified = t.at("verified");
    const auto result = result_at.find(l.segment_id);
    if (t.at("segment").is_object() && result != result_at.end()) {
      // The last frame showing the task, or the first later one that arrived (frames are best
      // effort), moved back by the frames between them.
      const std::uint64_t last = t.at("segment").at("true_last_frame");
      const auto frame = frame_at.lower_bound(last);
      if (frame != frame_at.end()) {
        const double back_s = static_cast<double>(frame->first - last) * period_s;
        l.latency_s =
            std::chrono::duration<double>(result->second - frame->second).count() + back_s;
      }
    }
    out.push_back(l);
  }
  return out;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "e2e_latency: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--runs") {
      o.runs = std::stoi(value());
    } else if (a == "--time-scale") {
      o.time_scale = std::stod(value());
    } else if (a == "--recognizer") {
      o.recognizer = value();
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr,
                   "usage: e2e_latency [SCENARIO] [--runs N] [--time-scale X] "
                   "[--recognizer pcl|ppf]\n");
      std::exit(2);
    } else {
      o.scenario = a;
    }
  }
  return o;
}

}  // namespace
}  // namespace apo

int main(int argc, char** argv) try {
  const apo::Options o = apo::parse(argc, argv);
  const double settle_wall_s = apo::settle_time_s() / o.time_scale;
  const double budget_s = 0.5 + settle_wall_s;
  std::printf(
      "last frame of a task -> its verified result, scenario %s at %gx, recognizer %s, %d runs\n"
      "  budget 0.500 s + settle %.3f s = %.3f s\n",
      o.scenario.c_str(), o.time_scale, o.recognizer.c_str(), o.runs, settle_wall_s, budget_s);
  std::vector<double> all;
  bool over = false;
  bool failed = false;
  for (int run = 0; run < o.runs; ++run) {
    const auto tasks = apo::run_once(o, run);
    if (!tasks) {
      return 1;
    }
    for (const apo::TaskLatency& t : *tasks) {
      if (!t.latency_s) {
        std::printf("  run %d task %llu %-10s no result\n", run + 1,
                    static_cast<unsigned long long>(t.segment_id), t.object.c_str());
        failed = true;
        continue;
      }
      all.push_back(*t.latency_s);
      over = over || *t.latency_s > budget_s;
      failed = failed || !t.verified;
      std::printf("  run %d task %llu %-10s %.3f s  (%.3f s after the settle time)%s%s\n", run + 1,
                  static_cast<unsigned long long>(t.segment_id), t.object.c_str(), *t.latency_s,
                  *t.latency_s - settle_wall_s, t.verified ? "" : "  NOT VERIFIED",
                  *t.latency_s > budget_s ? "  OVER BUDGET" : "");
    }
  }
  if (!all.empty()) {
    std::sort(all.begin(), all.end());
    std::printf("  %zu tasks: min %.3f s, median %.3f s, max %.3f s; budget %.3f s: %s\n",
                all.size(), all.front(), all[all.size() / 2], all.back(), budget_s,
                over ? "EXCEEDED" : "met");
  }
  if (failed) {
    std::printf("  some tasks were not verified (the latency of those is still shown)\n");
  }
  return over ? 1 : 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "e2e_latency: %s\n", e.what());
  return 1;
}
