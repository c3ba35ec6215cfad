// The live recognizer swap of issue 10 by the launcher, over real processes: `apo demo paper`
// runs the simulator and every stage but the recognizer; the recognizer runs under a launcher of
// its own (`apo launch deploy/launch/pipeline.json --only recognizer`, APO_RECOGNIZER choosing the
// implementation). At one moment of one task that launcher is stopped (SIGTERM: it stops the
// recognizer) and one with the other implementation is started, on the same state directory.
// Goal: every task recognized and verified, one plan and one execution result per segment.
// (The same swap under systemd, `apo-recognizer@pcl` -> `@ppf`: tests/systemd/nspawn_test.cpp.)

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "temp_dir.hpp"
#include "test_domain.hpp"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using apo::testing::Process;

constexpr int kTasks = 3;
constexpr double kTimeScale = 2.0;

std::string source_dir() {
  const char* dir = std::getenv("APO_SOURCE_DIR");
  return dir != nullptr ? dir : "";
}

// The executable of the recognizer a launcher started ("[launch] recognizer started (pid N)"),
// while it runs.
std::string program_of(const Process& launcher) {
  const std::string& text = launcher.stderr_text();
  const std::string marker = "[launch] recognizer started (pid ";
  const std::size_t at = text.rfind(marker);
  if (at == std::string::npos) {
    return "(not started)";
  }
  const std::string pid = text.substr(at + marker.size(), text.find(')', at) - at - marker.size());
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/" + pid + "/exe", ec);
  return ec ? "(pid " + pid + " is gone)" : exe.filename().string();
}

struct Swap {
  std::string from;    // the implementation that runs first
  std::string to;      // the one that replaces it
  std::string moment;  // "between" (after task k's result), "moving", "capture"
  int task = 1;
};

std::string name(const Swap& s) {
  return s.from + "_to_" + s.to + "_" + s.moment + "_task" + std::to_string(s.task);
}

void PrintTo(const Swap& s, std::ostream* os) { *os << name(s); }

class RecognizerSwapTest : public ::testing::TestWithParam<Swap> {
 protected:
  void SetUp() override {
    ASSERT_FALSE(source_dir().empty()) << "APO_SOURCE_DIR is not set (ctest sets it)";
    // The demo's launch file: the shipped one without the recognizer.
    std::ifstream in(fs::path(source_dir()) / "deploy/launch/pipeline.json");
    nlohmann::json launch = nlohmann::json::parse(in);
    nlohmann::json services = nlohmann::json::array();
    for (const nlohmann::json& s : launch.at("services")) {
      if (s.at("name") != "recognizer") {
        services.push_back(s);
      }
    }
    ASSERT_EQ(services.size(), launch.at("services").size() - 1);
    launch["services"] = services;
    launch["name"] = "pipeline-without-recognizer";
    launch_file_ = dir_.path() / "pipeline.json";
    std::ofstream(launch_file_) << launch.dump(2) << '\n';
    fs::create_directories(dir_.path() / "recognizer-state");
  }

  // `apo launch pipeline.json --only recognizer` with implementation `impl`.
  std::unique_ptr<Process> start_recognizer(const std::string& impl) {
    return std::make_unique<Process>(
        std::vector<std::string>{apo::testing::bin_dir() + "/apo", "launch",
                                 source_dir() + "/deploy/launch/pipeline.json", "--only",
                                 "recognizer"},
        std::map<std::string, std::string>{
            {"APO_DOMAIN_ID", std::to_string(apo::testing::claimed_domain())},
            {"APO_RECOGNIZER", impl},
            {"STATE_DIRECTORY", (dir_.path() / "recognizer-state").string()}});
  }

  apo::testing::TempDir dir_{"apo-recognizer-swap"};
  fs::path launch_file_;
};

TEST_P(RecognizerSwapTest, NoTaskIsLost) {
  const Swap& swap = GetParam();
  const fs::path summary = dir_.path() / "summary.json";
  std::unique_ptr<Process> recognizer = start_recognizer(swap.from);
  ASSERT_TRUE(recognizer->wait_for_stderr("[launch] recognizer ready", 30s))
      << recognizer->stderr_text();

  Process demo({apo::testing::bin_dir() + "/apo", "demo", "paper", "--launch",
                launch_file_.string(), "--verbose", "--summary", summary.string(), "--domain",
                std::to_string(apo::testing::claimed_domain()), "--time-scale",
                std::to_string(kTimeScale), "--timeout", "200"});

  // Waits for the moment, draining the recognizer's output meanwhile.
  const std::string k = std::to_string(swap.task);
  const auto deadline = Clock::now() + 150s;
  bool reached = false;
  std::size_t verified = 0;
  while (!reached && Clock::now() < deadline && !demo.wait(0ms)) {
    (void)recognizer->wait(0ms);
    if (swap.moment == "between") {
      // The demo prints a task on stdout once its execution result is in.
      if (const auto line = demo.read_line(50ms)) {
        verified += line->find("recognized and verified") != std::string::npos ? 1 : 0;
        reached = line->find("task " + k + "/") != std::string::npos;
      }
    } else {
      const std::string trigger = swap.moment == "moving"
                                      ? "segmenter: segment " + k + " task_started"
                                      : "(post segment " + k + ")";
      reached = demo.wait_for_stderr(trigger, 50ms);
    }
  }
  ASSERT_TRUE(reached) << "the moment never came\n" << demo.stderr_text();
  if (swap.moment == "moving") {
    std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(600 / kTimeScale)));
  }

  // Break before make: two recognizers at once would publish two world models per segment.
  recognizer->signal(SIGTERM);
  const std::optional<int> stopped = recognizer->wait(20s);
  ASSERT_TRUE(stopped.has_value()) << recognizer->stderr_text();
  EXPECT_EQ(*stopped, 0) << recognizer->stderr_text();
  recognizer = start_recognizer(swap.to);
  EXPECT_TRUE(recognizer->wait_for_stderr("[launch] recognizer ready", 30s))
      << recognizer->stderr_text();
  EXPECT_EQ(program_of(*recognizer), "apo-recognizer-" + swap.to) << recognizer->stderr_text();

  const std::optional<int> status = demo.wait(200s);
  ASSERT_TRUE(status.has_value()) << demo.stderr_text();
  EXPECT_EQ(*status, 0) << demo.stderr_text() << "\n--- the new recognizer:\n"
                        << recognizer->stderr_text();

  std::ifstream in(summary);
  ASSERT_TRUE(in) << "no summary\n" << demo.stderr_text();
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s.value("tasks_ok", 0), kTasks) << s.dump(2);
  for (const char* topic : {"task_plan", "execution_result"}) {
    for (int task = 1; task <= kTasks; ++task) {
      EXPECT_EQ(s["samples_per_segment"][topic].value(std::to_string(task), 0), 1)
          << topic << " samples of segment " << task << "\n"
          << s.dump(2);
    }
  }
  recognizer->signal(SIGTERM);
  EXPECT_TRUE(recognizer->wait(20s).has_value());
}

INSTANTIATE_TEST_SUITE_P(Swaps, RecognizerSwapTest,
                         ::testing::Values(Swap{"pcl", "ppf", "between", 1},
                                           Swap{"ppf", "pcl", "capture", 2},
                                           Swap{"pcl", "ppf", "moving", 3}),
                         [](const ::testing::TestParamInfo<Swap>& info) {
                           return name(info.param);
                         });

}  // namespace
