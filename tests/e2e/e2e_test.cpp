// End to end over real processes: `apo demo SCENARIO` starts apo-sensor-sim and the five stages
// (segmenter, recognizer, relation classifier, planner, executor) as separate processes on this
// test's own DDS domain, and the tests check its JSON summary against the scenario files: every
// task observed (segmented, the right object recognized near its true pose), its relation path
// as Table I gives it, planned as the chain of task models of that path, executed in Bullet and
// verified. The paper's three tasks; and each shipped scenario, which together cover the
// thirteen task models of Fig. 10. Also: a stage that crashes, a timeout and SIGINT end the demo
// with an error and leave no process behind.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "temp_dir.hpp"

namespace apo {
namespace {

using apo::testing::TempDir;

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

fs::path source_dir() {
  const char* env = std::getenv("APO_SOURCE_DIR");
  return env != nullptr && *env != '\0' ? fs::path(env) : fs::path(APO_TEST_SOURCE_DIR);
}

// Scenarios play faster than real time to keep the suite short; APO_E2E_TIME_SCALE overrides.
std::string time_scale() {
  const char* env = std::getenv("APO_E2E_TIME_SCALE");
  return env != nullptr && *env != '\0' ? env : "2";
}

// The recognizer implementation; APO_E2E_RECOGNIZER=ppf runs the suite with the other one.
std::string recognizer() {
  const char* env = std::getenv("APO_E2E_RECOGNIZER");
  return env != nullptr && *env != '\0' ? env : "pcl";
}

// Another launch file than deploy/launch/pipeline.json (a deployment variant), if APO_E2E_LAUNCH
// names one.
std::vector<std::string> launch_args() {
  const char* env = std::getenv("APO_E2E_LAUNCH");
  return env != nullptr && *env != '\0' ? std::vector<std::string>{"--launch", env}
                                        : std::vector<std::string>{};
}

const std::vector<std::string>& shipped_scenarios() {
  static const std::vector<std::string> names = {
      "paper",     "paper_crenel", "corner",    "slot",     "bridge",
      "channel_a", "channel_b",    "channel_c", "channel_d"};
  return names;
}

// The tasks of a scenario file: object and expected relation path.
struct ScenarioTask {
  std::string object;
  std::string expected_path;
};

std::vector<ScenarioTask> scenario_tasks(const std::string& name) {
  std::ifstream in(source_dir() / "deploy" / "scenarios" / (name + ".json"));
  const nlohmann::json j = nlohmann::json::parse(in);
  std::vector<ScenarioTask> tasks;
  for (const auto& t : j.at("tasks")) {
    tasks.push_back({t.at("object").get<std::string>(), t.value("expected_path", "")});
  }
  return tasks;
}

// The assembly task models of a relation path (Fig. 10 arcs), in order: "SACF" -> S-to-A,
// A-to-C, C-to-F.
std::vector<std::string> arcs(const std::string& path) {
  std::vector<std::string> out;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    out.push_back(std::string{path[i]} + "-to-" + path[i + 1]);
  }
  return out;
}

struct Line {
  std::string text;
  Clock::time_point at;
};

// One `apo demo` process, its output lines with their arrival times.
class Demo {
 public:
  explicit Demo(std::vector<std::string> args)
      : summary_(dir_.path() / "summary.json"), process_(argv(std::move(args))) {}

  // Reads output until the process ends (or `timeout`); the exit status.
  std::optional<int> finish(std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (auto line = process_.read_line(std::min(left, std::chrono::milliseconds(500)))) {
        lines_.push_back({*line, Clock::now()});
        continue;
      }
      if (auto status = process_.wait(0ms)) {
        while (auto line = process_.read_line(0ms)) {
          lines_.push_back({*line, Clock::now()});
        }
        return status;
      }
    }
    return std::nullopt;
  }

  // Reads output until a line matches `pattern`; its match.
  std::optional<std::smatch> wait_for(const std::regex& pattern,
                                      std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    while (Clock::now() < deadline) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      auto line = process_.read_line(left);
      if (!line) {
        return std::nullopt;
      }
      lines_.push_back({*line, Clock::now()});
      std::smatch m;
      if (std::regex_search(lines_.back().text, m, pattern)) {
        return m;
      }
    }
    return std::nullopt;
  }

  nlohmann::json summary() const {
    std::ifstream in(summary_);
    return nlohmann::json::parse(in);
  }
  const std::vector<Line>& lines() const { return lines_; }
  std::string output() const {
    std::string out;
    for (const Line& l : lines_) {
      out += l.text + "\n";
    }
    return out + process_.stderr_text();
  }
  // Pids of the stages, from the "pipeline up" line.
  std::vector<pid_t> stage_pids() const {
    std::vector<pid_t> pids;
    const std::regex pid(R"(\(pid (\d+)\))");
    for (const Line& l : lines_) {
      if (l.text.find("pipeline up") == std::string::npos) {
        continue;
      }
      for (auto it = std::sregex_iterator(l.text.begin(), l.text.end(), pid);
           it != std::sregex_iterator(); ++it) {
        pids.push_back(static_cast<pid_t>(std::stol((*it)[1])));
      }
    }
    return pids;
  }
  testing::Process& process() { return process_; }

 private:
  std::vector<std::string> argv(std::vector<std::string> args) {
    std::vector<std::string> a = {testing::bin_dir() + "/apo",
                                  "demo",
                                  "--domain",
                                  std::to_string(testing::test_domain()),
                                  "--summary",
                                  summary_.string(),
                                  "--recognizer",
                                  recognizer()};
    const std::vector<std::string> launch = launch_args();
    a.insert(a.end(), launch.begin(), launch.end());
    a.insert(a.end(), args.begin(), args.end());
    return a;
  }

  TempDir dir_;
  fs::path summary_;
  testing::Process process_;
  std::vector<Line> lines_;
};

// True once none of `pids` exists any more (they are the demo's grandchildren: reaped by its
// supervisor, so a gone pid does not linger as a zombie).
bool all_gone(const std::vector<pid_t>& pids, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    bool any = false;
    for (const pid_t pid : pids) {
      any = any || ::kill(pid, 0) == 0;
    }
    if (!any) {
      return true;
    }
    if (Clock::now() >= deadline) {
      return false;
    }
    std::this_thread::sleep_for(20ms);  // polling a condition with a bound
  }
}

// Every task of `scenario` in the summary: observed, planned, executed and verified.
void expect_scenario_verified(const std::string& scenario, const nlohmann::json& summary) {
  const std::vector<ScenarioTask> expected = scenario_tasks(scenario);
  EXPECT_EQ(summary.at("scenario"), scenario);
  EXPECT_TRUE(summary.at("ok").get<bool>()) << summary.at("error");
  EXPECT_EQ(summary.at("tasks_expected"), expected.size());
  EXPECT_EQ(summary.at("tasks_ok"), expected.size());
  EXPECT_TRUE(summary.at("extra_segments").empty()) << "a false task";
  ASSERT_EQ(summary.at("tasks").size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& t = summary.at("tasks")[i];
    SCOPED_TRACE(scenario + " task " + std::to_string(i + 1) + " (" + expected[i].object + ")");
    EXPECT_EQ(t.at("segment_id"), i + 1);
    EXPECT_EQ(t.at("instance_id"), expected[i].object);
    EXPECT_TRUE(t.at("ok").get<bool>()) << t.at("problems").dump();
    EXPECT_TRUE(t.at("warnings").empty()) << t.at("warnings").dump();

    // Observed: segmented within 2 frames of the truth, the right object within 3 mm and 2°.
    const nlohmann::json& seg = t.at("segment");
    ASSERT_TRUE(seg.is_object());
    EXPECT_NEAR(seg.at("first_frame").get<double>(), seg.at("true_first_frame").get<double>(), 2.0);
    EXPECT_NEAR(seg.at("last_frame").get<double>(), seg.at("true_last_frame").get<double>(), 2.0);
    const nlohmann::json& rec = t.at("recognition");
    ASSERT_TRUE(rec.is_object());
    EXPECT_EQ(rec.at("instance_id"), expected[i].object);
    EXPECT_EQ(rec.at("model_id"), t.at("model_id"));
    EXPECT_LE(rec.at("position_error_m").get<double>(), 0.003);
    EXPECT_LE(rec.at("orientation_error_rad").get<double>(), 2.0 * M_PI / 180.0);

    // The relation path of Table I's disassembly, as the scenario states it.
    const nlohmann::json& rel = t.at("relation");
    ASSERT_TRUE(rel.is_object());
    const std::string& path = expected[i].expected_path;
    ASSERT_FALSE(path.empty()) << "every shipped task states its expected path";
    std::string got;
    for (const auto& r : rel.at("path")) {
      got += r.get<std::string>();
    }
    EXPECT_EQ(got, path);
    EXPECT_EQ(rel.at("pre"), std::string(1, path.front()));
    EXPECT_EQ(rel.at("post"), std::string(1, path.back()));

    // Planned: the chain of task models of that path (after the warehouse detach and the
    // transport when the object came from the warehouse table).
    const nlohmann::json& plan = t.at("plan");
    ASSERT_TRUE(plan.is_object());
    EXPECT_EQ(plan.at("status").get<std::string>(), "ok");
    std::vector<std::string> assembly;
    for (const auto& s : plan.at("steps")) {
      const std::string model = s.at("task_model");
      if (model != "A-to-S" && model != "S-to-S") {
        assembly.push_back(model);
      }
    }
    EXPECT_EQ(assembly, arcs(path));

    // Executed and verified: the achieved relation is the observed one.
    const nlohmann::json& exe = t.at("execution");
    ASSERT_TRUE(exe.is_object());
    EXPECT_EQ(exe.at("verdict").get<std::string>(), "verified") << exe.at("reason");
    EXPECT_EQ(exe.at("achieved_relation"), rel.at("post"));
    EXPECT_EQ(exe.at("expected_relation"), rel.at("post"));
    for (const auto& s : exe.at("steps")) {
      EXPECT_EQ(s.at("status").get<std::string>(), "succeeded") << s.at("reason");
    }
  }
}

// Long enough for any shipped scenario at the suite's time scale on a loaded machine.
constexpr auto kDemoTimeout = 240s;

TEST(E2eTest, PaperThreeTasks) {
  Demo demo({"paper", "--time-scale", time_scale()});
  const auto status = demo.finish(kDemoTimeout);
  ASSERT_TRUE(status.has_value()) << "apo demo did not end\n" << demo.output();
  EXPECT_EQ(*status, 0) << demo.output();
  const nlohmann::json summary = demo.summary();
  expect_scenario_verified("paper", summary);

  // Fig. 14, 19, 20: the castle onto the table, the block onto the castle, the stick into the
  // block's hole (and down onto the crenel floor).
  const auto& tasks = summary.at("tasks");
  ASSERT_EQ(tasks.size(), 3U);
  EXPECT_EQ(tasks[0].at("relation").at("post").get<std::string>(), "A");
  EXPECT_EQ(tasks[1].at("relation").at("post").get<std::string>(), "A");
  EXPECT_EQ(tasks[2].at("relation").at("post").get<std::string>(), "H");
  EXPECT_EQ(summary.at("task_models"),
            (std::vector<std::string>{"S-to-A", "S-to-E", "E-to-H", "A-to-S", "S-to-S"}));

  // Each task's block is printed as soon as the task is done, not at the end: the first task's
  // line comes while the other two are still being demonstrated.
  std::map<int, Clock::time_point> printed;
  for (const Line& l : demo.lines()) {
    std::smatch m;
    static const std::regex task(R"(^task (\d+)/3 )");
    if (std::regex_search(l.text, m, task)) {
      printed[std::stoi(m[1])] = l.at;
    }
  }
  ASSERT_EQ(printed.size(), 3U) << demo.output();
  const double scale = std::stod(time_scale());
  const double between_s = (tasks[2].at("segment").at("last_frame").get<double>() -
                            tasks[0].at("segment").at("last_frame").get<double>()) /
                           30.0 / scale;
  EXPECT_GT(std::chrono::duration<double>(printed[3] - printed[1]).count(), 0.5 * between_s);
}

class ScenarioTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ScenarioTest, ObservedPlannedExecutedVerified) {
  Demo demo({GetParam(), "--time-scale", time_scale()});
  const auto status = demo.finish(kDemoTimeout);
  ASSERT_TRUE(status.has_value()) << "apo demo did not end\n" << demo.output();
  EXPECT_EQ(*status, 0) << demo.output();
  expect_scenario_verified(GetParam(), demo.summary());
}

INSTANTIATE_TEST_SUITE_P(Shipped, ScenarioTest,
                         ::testing::Values("paper_crenel", "corner", "slot", "bridge", "channel_a",
                                           "channel_b", "channel_c", "channel_d"),
                         [](const auto& info) { return info.param; });

// The paper's own Fig. 19-20 layout needs the observation corrected (the hole and the crenel
// agree only after the block is moved on the castle), with either recognizer.
TEST(E2eTest, PaperCrenelWithThePpfRecognizer) {
  Demo demo({"paper_crenel", "--recognizer", "ppf", "--time-scale", time_scale()});
  const auto status = demo.finish(kDemoTimeout);
  ASSERT_TRUE(status.has_value()) << "apo demo did not end\n" << demo.output();
  EXPECT_EQ(*status, 0) << demo.output();
  expect_scenario_verified("paper_crenel", demo.summary());
}

// The scenarios the ScenarioTest cases (and PaperThreeTasks) run end to end together plan all
// thirteen task models of Fig. 10; each case checks that its plans are exactly its paths' arcs.
TEST(E2eTest, ShippedScenariosCoverTheThirteenTaskModels) {
  std::set<std::string> seen;
  for (const std::string& name : shipped_scenarios()) {
    for (const ScenarioTask& t : scenario_tasks(name)) {
      for (const std::string& arc : arcs(t.expected_path)) {
        seen.insert(arc);
      }
    }
  }
  const std::set<std::string> thirteen = {"S-to-A", "S-to-B", "A-to-B", "A-to-C", "B-to-D",
                                          "S-to-E", "A-to-E", "B-to-E", "C-to-E", "D-to-E",
                                          "C-to-F", "D-to-G", "E-to-H"};
  EXPECT_EQ(seen, thirteen);
}

// A stage that dies is an error that names it; the demo stops everything else and exits 1.
TEST(E2eTest, StageCrashEndsTheDemoWithAnError) {
  Demo demo({"paper", "--time-scale", time_scale()});
  ASSERT_TRUE(demo.wait_for(std::regex("pipeline up"), 60s)) << demo.output();
  const std::vector<pid_t> pids = demo.stage_pids();
  ASSERT_EQ(pids.size(), 6U) << demo.output();
  const std::regex planner(R"(planner \(pid (\d+)\))");
  std::smatch m;
  const std::string up = demo.lines().back().text;
  ASSERT_TRUE(std::regex_search(up, m, planner)) << up;
  ::kill(static_cast<pid_t>(std::stol(m[1])), SIGKILL);
  const auto status = demo.finish(60s);
  ASSERT_TRUE(status.has_value()) << demo.output();
  EXPECT_EQ(*status, 1);
  EXPECT_NE(demo.output().find("stage planner ended during the demo: planner exited with signal 9"),
            std::string::npos)
      << demo.output();
  EXPECT_TRUE(all_gone(pids, 10s)) << "a stage outlived the demo";
  const nlohmann::json summary = demo.summary();
  EXPECT_FALSE(summary.at("ok").get<bool>());
  EXPECT_NE(summary.at("error").get<std::string>().find("planner"), std::string::npos);
}

// SIGINT stops every process the demo started; the exit status says it was interrupted.
TEST(E2eTest, SigintStopsEveryProcess) {
  Demo demo({"paper", "--time-scale", time_scale()});
  ASSERT_TRUE(demo.wait_for(std::regex("pipeline up"), 60s)) << demo.output();
  const std::vector<pid_t> pids = demo.stage_pids();
  ASSERT_EQ(pids.size(), 6U) << demo.output();
  demo.process().signal(SIGINT);
  const auto status = demo.finish(60s);
  ASSERT_TRUE(status.has_value()) << demo.output();
  EXPECT_EQ(*status, 130) << demo.output();
  EXPECT_TRUE(all_gone(pids, 10s)) << "a stage outlived the demo";
  EXPECT_TRUE(demo.summary().at("interrupted").get<bool>());
}

// A timeout names where each unfinished task got stuck and exits 1.
TEST(E2eTest, TimeoutIsAnErrorThatSaysWhereTasksStopped) {
  // In real time the first task starts 2.5 s after the pipeline is up.
  Demo demo({"paper", "--time-scale", "1", "--timeout", "2"});
  const auto status = demo.finish(60s);
  ASSERT_TRUE(status.has_value()) << demo.output();
  EXPECT_EQ(*status, 1);
  const std::string out = demo.output();
  EXPECT_NE(out.find("timed out after 2.0 s with 0 of 3 tasks done"), std::string::npos) << out;
  EXPECT_NE(out.find("task 1 (castle-1): no task-started event from the segmenter"),
            std::string::npos)
      << out;
  EXPECT_TRUE(all_gone(demo.stage_pids(), 10s));
}

TEST(E2eTest, BadCommandLinesAreUsageErrors) {
  {
    testing::Process p({testing::bin_dir() + "/apo", "demo", "no_such_scenario"});
    EXPECT_EQ(p.wait(30s), 2);
    EXPECT_NE(p.stderr_text().find("no scenario 'no_such_scenario'"), std::string::npos)
        << p.stderr_text();
    EXPECT_NE(p.stderr_text().find("shipped: bridge, channel_a"), std::string::npos);
  }
  {
    testing::Process p({testing::bin_dir() + "/apo", "demo", "--recognizer", "sift"});
    EXPECT_EQ(p.wait(30s), 2);
    EXPECT_NE(p.stderr_text().find("--recognizer: expected pcl or ppf, got 'sift'"),
              std::string::npos)
        << p.stderr_text();
  }
  {
    testing::Process p({testing::bin_dir() + "/apo", "demo", "--time-scale", "0"});
    EXPECT_EQ(p.wait(30s), 2);
  }
}

}  // namespace
}  // namespace apo
