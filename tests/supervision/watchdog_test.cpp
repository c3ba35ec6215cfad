// The launcher's watchdog over a real stage: apo-relation-classifier with its shipped config,
// under `apo-launch` with restart on-failure and a watchdog, is stopped with SIGSTOP (it hangs:
// its loop no longer pings WATCHDOG=1). The launcher must SIGKILL it within watchdog_s and start a
// new instance, which is up (READY=1, and heartbeating on apo/status) within watchdog_s plus a
// margin of the SIGSTOP.

#include <signal.h>

#include <chrono>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/prctl.h>

#include "launch_process.hpp"
#include "process.hpp"
#include "test_domain.hpp"

namespace apo {
namespace {

using namespace std::chrono_literals;
using launch::testing::CapturedProcess;
using launch::testing::pid_in_line;
using launch::testing::TempDir;
using launch::testing::wait_gone;
using Clock = std::chrono::steady_clock;

constexpr double kWatchdogS = 2.0;

class WatchdogTest : public ::testing::Test {
 protected:
  void SetUp() override { ::prctl(PR_SET_CHILD_SUBREAPER, 1); }
  void TearDown() override {
    // A stopped child ignores the SIGTERM its dying launcher sends: end what this test stopped.
    for (const pid_t pid : stopped_) {
      if (!wait_gone(pid, 0ms)) {
        ::kill(pid, SIGKILL);
        wait_gone(pid);
      }
    }
  }

  std::vector<pid_t> stopped_;
  TempDir dir_;
};

TEST_F(WatchdogTest, AHungStageIsKilledAndRestartedWithinItsWatchdog) {
  const std::string domain = std::to_string(testing::claimed_domain());
  const nlohmann::json file = {
      {"name", "watchdog"},
      {"environment",
       {{"APO_DOMAIN_ID", domain},
        {"APO_FASTDDS_PROFILE", "${APO_SOURCE_DIR}/deploy/fastdds/loopback.xml"}}},
      {"services",
       {{{"name", "relation-classifier"},
         {"command",
          {"${APO_BIN_DIR}/apo-relation-classifier", "--config",
           "${APO_SOURCE_DIR}/services/relation_classifier/config/relation_classifier.json"}},
         {"restart", "on-failure"},
         {"watchdog_s", kWatchdogS}}}}};
  const auto path = dir_.write("watchdog.json", file.dump(2));
  CapturedProcess launcher(
      {launch::testing::launcher_path(), path.string()},
      {{"XDG_RUNTIME_DIR", dir_.path().string()}, {"APO_BIN_DIR", testing::bin_dir()}});

  const auto ready = launcher.wait_for("[launch] relation-classifier ready (pid ", 60s);
  ASSERT_TRUE(ready) << launcher.output();
  const pid_t first = pid_in_line(*ready);
  ASSERT_GT(first, 0) << *ready;
  ASSERT_TRUE(
      launcher.wait_for("[relation-classifier] [info] relation-classifier running on "
                        "domain " +
                        domain))
      << launcher.output();

  ASSERT_EQ(::kill(first, SIGSTOP), 0);
  stopped_.push_back(first);
  const auto stopped_at = Clock::now();

  // Killed within watchdog_s (the last ping came at most half of it before the SIGSTOP).
  const auto killed = launcher.wait_for(
      "[launch] watchdog: relation-classifier sent no keep-alive "
      "for ",
      std::chrono::milliseconds(static_cast<int>(kWatchdogS * 1000) + 2000));
  ASSERT_TRUE(killed) << launcher.output();
  EXPECT_NE(killed->find(" s; killed (pid " + std::to_string(first) + ")"), std::string::npos)
      << *killed;
  EXPECT_LT(Clock::now() - stopped_at,
            std::chrono::milliseconds(static_cast<int>(kWatchdogS * 1000) + 500))
      << launcher.output();
  ASSERT_TRUE(wait_gone(first, 5s)) << "the stopped stage is still there";
  EXPECT_TRUE(
      launcher.wait_for("[launch] relation-classifier exited with signal 9, restarting "
                        "in 0.5 s (1/5)"))
      << launcher.output();

  // A new instance is up: READY=1 from another pid, within watchdog_s and a margin for the
  // back-off (0.5 s) and the start of a stage.
  const auto again = launcher.wait_for_line(
      [&](std::string_view line) {
        return line.starts_with("[launch] relation-classifier ready (pid ") &&
               pid_in_line(line) != first;
      },
      20s);
  ASSERT_TRUE(again) << launcher.output();
  const pid_t second = pid_in_line(*again);
  EXPECT_LT(Clock::now() - stopped_at,
            std::chrono::milliseconds(static_cast<int>(kWatchdogS * 1000) + 3000))
      << launcher.output();

  // ... and it is the one heartbeating on apo/status.
  testing::Process status({testing::bin_dir() + "/apo", "status", "--json"},
                          {{"APO_DOMAIN_ID", domain}});
  std::vector<nlohmann::json> rows;
  while (const auto line = status.read_line(20s)) {
    rows.push_back(nlohmann::json::parse(*line));
  }
  EXPECT_EQ(status.wait(20s), 0) << status.stderr_text();
  ASSERT_EQ(rows.size(), 1u) << status.stderr_text();
  EXPECT_EQ(rows[0].at("service"), "relation-classifier");
  EXPECT_EQ(rows[0].at("pid"), second);
  EXPECT_TRUE(rows[0].at("alive").get<bool>());

  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(30s), 0) << launcher.output();
  EXPECT_TRUE(wait_gone(second, 0ms));
}

}  // namespace
}  // namespace apo
