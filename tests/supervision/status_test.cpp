// `apo status` against three real stages (apo-relation-classifier, apo-planner, apo-segmenter
// with their shipped configs) on this test's own domain:
// - 20 one-shot calls (four at a time) each list exactly the three processes, once each;
// - a stage killed with SIGKILL is reported dead by `--watch` (text and JSON) within 2 s, and
//   the JSON event marks it "alive": false with the reason;
// - a stage stopped with SIGTERM is reported dead at once, as "stopped";
// - with nothing running, a one-shot call says so and exits 1.

#include <signal.h>

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "process.hpp"
#include "test_domain.hpp"

namespace apo {
namespace {

using namespace std::chrono_literals;
using testing::Process;
using Clock = std::chrono::steady_clock;

std::string bin(const std::string& name) { return testing::bin_dir() + "/" + name; }

std::string source(const std::string& path) {
  const char* dir = std::getenv("APO_SOURCE_DIR");
  return std::string(dir != nullptr ? dir : ".") + "/" + path;
}

std::map<std::string, std::string> domain_env() {
  return {{"APO_DOMAIN_ID", std::to_string(testing::claimed_domain())}};
}

struct Stage {
  std::string service;  // as in its heartbeat
  std::string program;
  std::string config;
};

const std::vector<Stage> kStages = {
    {"relation-classifier", "apo-relation-classifier",
     "services/relation_classifier/config/relation_classifier.json"},
    {"planner", "apo-planner", "services/planner/config/planner.json"},
    {"segmenter", "apo-segmenter", "services/segmenter/config/segmenter.json"},
};

class StatusTest : public ::testing::Test {
 protected:
  // Starts the three stages and waits until each says it runs.
  void start_stages() {
    for (const Stage& stage : kStages) {
      stages_[stage.service] = std::make_unique<Process>(
          std::vector<std::string>{bin(stage.program), "--config", source(stage.config)},
          domain_env());
    }
    for (const Stage& stage : kStages) {
      Process& p = *stages_.at(stage.service);
      ASSERT_TRUE(p.wait_for_stderr(stage.service + " running on domain", 60s))
          << stage.service << ": " << p.stderr_text();
    }
  }

  pid_t pid_of(const std::string& service) const { return stages_.at(service)->pid(); }
  Process& stage(const std::string& service) { return *stages_.at(service); }

  std::map<std::string, std::unique_ptr<Process>> stages_;
};

std::vector<nlohmann::json> json_lines(Process& p, std::chrono::milliseconds timeout) {
  std::vector<nlohmann::json> lines;
  while (const auto line = p.read_line(timeout)) {
    lines.push_back(nlohmann::json::parse(*line));
  }
  return lines;
}

// The next --watch --json event `event` for `service`, within `timeout`.
std::optional<nlohmann::json> next_event(Process& watch, const std::string& event,
                                         const std::string& service,
                                         std::chrono::milliseconds timeout) {
  const auto line = watch.wait_for_line(
      [&](const std::string& l) {
        const auto j = nlohmann::json::parse(l);
        return j.at("event") == event && j.at("service") == service;
      },
      timeout);
  if (!line) {
    return std::nullopt;
  }
  return nlohmann::json::parse(*line);
}

// Waits until `watch` has reported every stage as appeared.
void wait_for_all_appeared(Process& watch) {
  std::set<std::string> seen;
  const auto deadline = Clock::now() + 30s;
  while (seen.size() < kStages.size() && Clock::now() < deadline) {
    const auto line = watch.read_line(1s);
    if (!line) {
      continue;
    }
    const auto j = nlohmann::json::parse(*line);
    if (j.at("event") == "appeared") {
      seen.insert(j.at("service").get<std::string>());
    }
  }
  ASSERT_EQ(seen.size(), kStages.size()) << watch.stderr_text();
}

TEST_F(StatusTest, EveryOneShotCallListsEachProcessExactlyOnce) {
  start_stages();
  const std::set<std::pair<std::string, int>> expected = {
      {"relation-classifier", pid_of("relation-classifier")},
      {"planner", pid_of("planner")},
      {"segmenter", pid_of("segmenter")}};
  int runs = 0;
  for (int batch = 0; batch < 5; ++batch) {
    std::vector<std::unique_ptr<Process>> calls;
    for (int i = 0; i < 4; ++i) {
      calls.push_back(std::make_unique<Process>(
          std::vector<std::string>{bin("apo"), "status", "--json"}, domain_env()));
    }
    for (auto& call : calls) {
      ++runs;
      const auto lines = json_lines(*call, 20s);
      EXPECT_EQ(call->wait(20s), 0) << "run " << runs << ": " << call->stderr_text();
      std::set<std::pair<std::string, int>> listed;
      for (const auto& j : lines) {
        listed.emplace(j.at("service").get<std::string>(), j.at("pid").get<int>());
        EXPECT_TRUE(j.at("alive").get<bool>()) << "run " << runs << ": " << j.dump();
      }
      EXPECT_EQ(lines.size(), 3u) << "run " << runs << ": each process once";
      EXPECT_EQ(listed, expected) << "run " << runs;
    }
  }
  EXPECT_EQ(runs, 20);

  // The table: a header and one row per process.
  Process table({bin("apo"), "status"}, domain_env());
  std::vector<std::string> rows;
  while (const auto line = table.read_line(20s)) {
    rows.push_back(*line);
  }
  EXPECT_EQ(table.wait(20s), 0) << table.stderr_text();
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].rfind("SERVICE", 0), 0u) << rows[0];
  for (const Stage& s : kStages) {
    const std::string label = s.service + "@";
    size_t found = 0;
    for (const auto& row : rows) {
      found += row.rfind(label, 0) == 0 ? 1 : 0;
    }
    EXPECT_EQ(found, 1u) << s.service;
  }
}

TEST_F(StatusTest, AKilledProcessIsShownDeadWithinTwoSeconds) {
  start_stages();
  Process watch_json({bin("apo"), "status", "--watch", "--json"}, domain_env());
  Process watch_text({bin("apo"), "status", "--watch"}, domain_env());
  wait_for_all_appeared(watch_json);
  const std::string text_label = "planner@";
  ASSERT_TRUE(watch_text.wait_for_line(
      [&](const std::string& l) { return l.rfind("appeared: " + text_label, 0) == 0; }, 30s))
      << watch_text.stderr_text();

  const pid_t pid = pid_of("planner");
  const auto killed_at = Clock::now();
  stage("planner").signal(SIGKILL);
  const auto dead = next_event(watch_json, "dead", "planner", 5s);
  ASSERT_TRUE(dead.has_value()) << "no death reported: " << watch_json.stderr_text();
  EXPECT_LT(Clock::now() - killed_at, 2s);
  EXPECT_EQ((*dead).at("pid"), pid);
  EXPECT_EQ((*dead).at("alive"), false);
  EXPECT_TRUE((*dead).at("dead_reason").is_string()) << dead->dump();
  const auto text = watch_text.wait_for_line(
      [&](const std::string& l) {
        return l.rfind("dead: planner@", 0) == 0 &&
               l.find(":" + std::to_string(pid) + " (") != std::string::npos;
      },
      2s);
  ASSERT_TRUE(text.has_value()) << "the text watch printed no death";
  EXPECT_LT(Clock::now() - killed_at, 2500ms);

  // The others stay alive; a fresh one-shot call lists only them.
  Process call({bin("apo"), "status", "--json"}, domain_env());
  const auto lines = json_lines(call, 20s);
  EXPECT_EQ(call.wait(20s), 0) << call.stderr_text();
  std::set<std::string> listed;
  for (const auto& j : lines) {
    listed.insert(j.at("service").get<std::string>());
    EXPECT_TRUE(j.at("alive").get<bool>()) << j.dump();
  }
  EXPECT_EQ(listed, (std::set<std::string>{"relation-classifier", "segmenter"}));
}

TEST_F(StatusTest, AStoppedProcessIsShownDeadAsStopped) {
  start_stages();
  Process watch({bin("apo"), "status", "--watch", "--json"}, domain_env());
  wait_for_all_appeared(watch);
  stage("segmenter").signal(SIGTERM);
  EXPECT_EQ(stage("segmenter").wait(20s), 0) << stage("segmenter").stderr_text();
  const auto exited_at = Clock::now();
  const auto dead = next_event(watch, "dead", "segmenter", 5s);
  ASSERT_TRUE(dead.has_value()) << watch.stderr_text();
  EXPECT_LT(Clock::now() - exited_at, 2s);
  EXPECT_EQ((*dead).at("alive"), false);
  // Its last heartbeat says "stopping" and its writer unregisters as it goes. (Fast DDS does not
  // wait for the last sample's acknowledgement when the writer is deleted: should that heartbeat
  // be lost, the reason is "left the domain".)
  const std::string reason = (*dead).at("dead_reason");
  EXPECT_TRUE(reason == "stopped" || reason == "left the domain") << dead->dump();
}

TEST(StatusNoServiceTest, AOneShotCallWithNoAnswerExitsNonZero) {
  const auto start = Clock::now();
  Process call({bin("apo"), "status"}, domain_env());
  EXPECT_FALSE(call.read_line(20s).has_value()) << "no table";
  EXPECT_EQ(call.wait(20s), 1);
  EXPECT_NE(call.stderr_text().find("no service answered on domain " +
                                    std::to_string(testing::claimed_domain()) + " within "),
            std::string::npos)
      << call.stderr_text();
  // One discovery announcement period (0.5 s in the shipped profile) and the settle time, not
  // the whole --timeout.
  EXPECT_LT(Clock::now() - start, 6s);

  // A --timeout shorter than the announcement period bounds the wait.
  Process bounded({bin("apo"), "status", "--timeout", "0.3"}, domain_env());
  EXPECT_EQ(bounded.wait(20s), 1);
  EXPECT_NE(bounded.stderr_text().find(" within 0.3 s"), std::string::npos)
      << bounded.stderr_text();
}

}  // namespace
}  // namespace apo
