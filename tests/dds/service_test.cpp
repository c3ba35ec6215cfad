// A real service process (apo-relation-classifier) under the platform's rules: it reports itself
// on apo/status, drops and counts an invalid sample and keeps working, stops cleanly on SIGTERM,
// and refuses a bad command line or config with a message naming what is wrong.

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "process.hpp"

namespace apo {
namespace {

using namespace std::chrono_literals;
using testing::Process;

std::string bin(const std::string& name) { return testing::bin_dir() + "/" + name; }

std::map<std::string, std::string> domain_env() {
  return {{"APO_DOMAIN_ID", std::to_string(testing::test_domain())}};
}

std::string temp_file(const std::string& tag, const std::string& content) {
  const std::string path =
      "/tmp/apo-service-test-" + std::to_string(getpid()) + "-" + tag + ".json";
  std::ofstream(path) << content;
  return path;
}

// The heartbeat of `service` as JSON once it shows `pred`, from `apo status --watch --json`.
std::optional<nlohmann::json> watch_status(Process& watch, const std::string& service,
                                           const std::function<bool(const nlohmann::json&)>& pred,
                                           std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    const auto line = watch.read_line(std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now()));
    if (!line) {
      break;
    }
    const auto j = nlohmann::json::parse(*line);
    if (j["service"] == service && pred(j)) {
      return j;
    }
  }
  return std::nullopt;
}

TEST(ServiceTest, InvalidSampleIsDroppedCountedAndTheServiceKeepsRunning) {
  Process service({bin("apo-relation-classifier")}, domain_env());
  Process watch({bin("apo"), "status", "--watch", "--json"}, domain_env());
  ASSERT_TRUE(watch_status(watch, "relation-classifier",
                           [](const auto& j) { return j["state"] == "running"; }, 30s))
      << service.stderr_text();

  msg::WorldModel bad = msg::testing::sample<msg::WorldModel>();
  bad.segment_id(9);  // disagrees with header.segment_id: the reader's validator rejects it
  const std::string bad_file = temp_file("bad", msg::to_json(bad).dump());
  Process pub({bin("apo"), "topic", "pub", "apo/world/model", "@" + bad_file, "--once",
               "--wait-readers", "1"},
              domain_env());
  EXPECT_EQ(pub.wait(30s), 0) << pub.stderr_text();
  // The heartbeat turns "degraded" with the drop counted and the reason as last error.
  const auto degraded = watch_status(
      watch, "relation-classifier", [](const auto& j) { return j["state"] == "degraded"; }, 30s);
  ASSERT_TRUE(degraded.has_value()) << service.stderr_text();
  EXPECT_EQ((*degraded)["dropped_invalid"], 1);
  EXPECT_NE((*degraded)["last_error"].template get<std::string>().find(
                "segment_id 9 differs from header.segment_id 2"),
            std::string::npos);
  EXPECT_TRUE((*degraded)["alive"].template get<bool>());
  std::remove(bad_file.c_str());

  service.signal(SIGTERM);
  EXPECT_EQ(service.wait(10s), 0) << service.stderr_text();
}

TEST(ServiceTest, UnknownArgumentIsAUsageError) {
  Process service({bin("apo-relation-classifier"), "--frobnicate"}, domain_env());
  EXPECT_EQ(service.wait(20s), 2);
  EXPECT_NE(service.stderr_text().find("unknown argument '--frobnicate'"), std::string::npos);
}

TEST(ServiceTest, UnknownConfigKeyIsNamed) {
  const std::string config = temp_file("config", R"({"contacts": {"distance_tolerance": 0.001}})");
  Process service({bin("apo-relation-classifier"), "--config", config}, domain_env());
  EXPECT_EQ(service.wait(20s), 1);
  EXPECT_NE(service.stderr_text().find("distance_tolerance"), std::string::npos)
      << service.stderr_text();
  EXPECT_NE(service.stderr_text().find(config), std::string::npos) << service.stderr_text();
  std::remove(config.c_str());
}

TEST(ServiceTest, TruncatedConfigIsNamed) {
  const std::string config = temp_file("truncated", R"({"contacts": {"distance_tol)");
  Process service({bin("apo-relation-classifier"), "--config", config}, domain_env());
  EXPECT_EQ(service.wait(20s), 1);
  EXPECT_NE(service.stderr_text().find(config), std::string::npos) << service.stderr_text();
  std::remove(config.c_str());
}

}  // namespace
}  // namespace apo
