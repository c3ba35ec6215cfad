// The launcher as a real process supervising real child processes (the test helper).

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/prctl.h>

#include "launch_process.hpp"

namespace apo::launch::testing {
namespace {

using Json = nlohmann::json;

constexpr const char* kHelper = APO_LAUNCH_TEST_HELPER;

class LaunchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // Children orphaned by a killed launcher come to this process, which reaps them.
    ::prctl(PR_SET_CHILD_SUBREAPER, 1);
  }

  void TearDown() override {
    // Whatever a failed test left running is ended here, by pid.
    for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
      if (entry.path().extension() == ".pids") {
        for (const pid_t pid : read_pids(entry.path())) {
          if (!wait_gone(pid, 0ms)) {
            ::kill(pid, SIGKILL);
            wait_gone(pid);
          }
        }
      }
    }
  }

  // A service running the test helper with `args`; its pid goes to <name>.pids.
  Json helper(const std::string& name, std::vector<std::string> args) const {
    std::vector<std::string> command = {kHelper, "--pid-file", pids_file(name)};
    command.insert(command.end(), args.begin(), args.end());
    return Json{{"name", name}, {"command", command}, {"restart_backoff_s", {0.05, 0.2}}};
  }

  // The launcher's environment: its runtime directory inside the test's, so that even a
  // SIGKILLed launcher leaves nothing behind.
  std::vector<std::pair<std::string, std::string>> env() const {
    return {{"XDG_RUNTIME_DIR", dir_.path().string()}};
  }

  std::string pids_file(const std::string& name) const {
    return (dir_.path() / (name + ".pids")).string();
  }

  std::string write_launch_file(const Json& services, const Json& extra = Json::object()) const {
    Json file = extra;
    file["services"] = services;
    return dir_.write("test.json", file.dump(2)).string();
  }

  TempDir dir_;
};

TEST_F(LaunchTest, PrefixesEachLineWithTheServiceName) {
  const auto file = write_launch_file(
      Json::array({helper("talker", {"--out", "hello", "--out", "second line", "--err", "oops",
                                     "--partial", "no newline", "--exit", "0"})}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.count("[talker] hello"), 1u) << launcher.output();
  EXPECT_EQ(launcher.count("[talker] second line"), 1u);
  EXPECT_EQ(launcher.count("[talker] oops"), 1u);
  EXPECT_EQ(launcher.count("[talker] no newline"), 1u);
  EXPECT_TRUE(launcher.wait_for("[launch] talker exited with status 0"));
}

TEST_F(LaunchTest, RelaysStatusAndPassesEnvironment) {
  Json service = helper("env", {"--print-env", "APO_TEST_VALUE", "--print-env", "NOTIFY_SOCKET",
                                "--print-env", "STATE_DIRECTORY", "--status", "warming up"});
  service["environment"] = {{"APO_TEST_VALUE", "${APO_TEST_BASE}-service"}};
  const auto file =
      write_launch_file(Json::array({service}), {{"environment", {{"APO_TEST_BASE", "file"}}}});
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(launcher.wait_for("[launch] env status: warming up")) << launcher.output();
  // Output comes over a pipe, the status over the notify socket: either may come first.
  EXPECT_TRUE(launcher.wait_for("[env] APO_TEST_VALUE=file-service")) << launcher.output();
  const auto socket = launcher.wait_for("[env] NOTIFY_SOCKET=/");
  EXPECT_TRUE(socket) << launcher.output();
  // As systemd's StateDirectory=: a directory of the launcher's run, kept across restarts.
  const auto state = launcher.wait_for("[env] STATE_DIRECTORY=/");
  ASSERT_TRUE(state) << launcher.output();
  EXPECT_NE(state->find("/state"), std::string::npos) << *state;
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
}

TEST_F(LaunchTest, RestartsACrashedService) {
  const auto state = (dir_.path() / "crash.count").string();
  const auto file =
      write_launch_file(Json::array({helper("crasher", {"--crash-times", "1", "--state", state})}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(launcher.wait_for_count("[launch] crasher ready", 2)) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] crasher exited with signal 11, restarting in 0.05 s (1/5)"),
            1u)
      << launcher.output();
  const auto pids = read_pids(pids_file("crasher"));
  ASSERT_EQ(pids.size(), 2u);
  EXPECT_TRUE(wait_gone(pids[0], 0ms));
  EXPECT_FALSE(wait_gone(pids[1], 0ms)) << "the restarted instance is running";
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_TRUE(wait_gone(pids[1]));
}

TEST_F(LaunchTest, GivesUpAfterMaxRestarts) {
  Json crasher = helper("crasher", {"--crash"});
  crasher["max_restarts"] = 2;
  Json steady = helper("steady", {});
  const auto file = write_launch_file(Json::array({crasher, steady}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(
      launcher.wait_for("[launch] crasher exited with signal 11, giving up after 2 restarts"))
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] crasher ready"), 3u) << launcher.output();
  EXPECT_EQ(launcher.count("restarting in 0.05 s (1/2)"), 1u);
  EXPECT_EQ(launcher.count("restarting in 0.1 s (2/2)"), 1u) << "back-off doubles";
  EXPECT_EQ(read_pids(pids_file("crasher")).size(), 3u);
  // The other service keeps running; at the end the launcher reports the failure.
  ASSERT_TRUE(launcher.wait_for("[launch] steady ready"));
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 1) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] failed permanently: crasher"), 1u) << launcher.output();
}

TEST_F(LaunchTest, RestartCountStartsOverAfterAStableRun) {
  // Each instance is up for 0.2 s, longer than restart_reset_s: every crash is the first.
  const auto state = (dir_.path() / "crash.count").string();
  Json flaky = helper("flaky", {"--crash-times", "3", "--state", state, "--delay-ms", "200"});
  flaky["max_restarts"] = 1;
  flaky["restart_reset_s"] = 0.1;
  const auto file = write_launch_file(Json::array({flaky}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(launcher.wait_for_count("[launch] flaky ready", 4)) << launcher.output();
  EXPECT_EQ(launcher.count("restarting in 0.05 s (1/1)"), 3u) << launcher.output();
  EXPECT_EQ(launcher.count("giving up"), 0u) << launcher.output();
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
}

TEST_F(LaunchTest, ExitsOnItsOwnWhenEveryServiceHasEnded) {
  Json failing = helper("failing", {"--exit", "3"});
  failing["restart"] = "never";
  const auto file = write_launch_file(Json::array({failing, helper("done", {"--exit", "0"})}));
  CapturedProcess launcher({launcher_path(), file}, env());
  EXPECT_EQ(launcher.wait_exit(), 1) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] failing exited with status 3, not restarting"), 1u)
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] done exited with status 0"), 1u) << launcher.output();
}

TEST_F(LaunchTest, SigtermStopsEveryChild) {
  Json stubborn = helper("stubborn", {"--ignore-term"});
  stubborn["stop_timeout_s"] = 0.3;
  const auto grandchildren = (dir_.path() / "grandchild.pids").string();
  const auto file = write_launch_file(
      Json::array({helper("a", {}), helper("b", {"--grandchild", grandchildren}), stubborn}));
  CapturedProcess launcher({launcher_path(), file}, env());
  for (const char* name : {"a", "b", "stubborn"}) {
    ASSERT_TRUE(launcher.wait_for(std::string("[launch] ") + name + " ready")) << launcher.output();
  }
  std::vector<pid_t> pids;
  for (const char* name : {"a", "b", "stubborn"}) {
    const auto p = read_pids(pids_file(name));
    ASSERT_EQ(p.size(), 1u);
    pids.push_back(p[0]);
  }
  const auto grandchild = read_pids(grandchildren);
  ASSERT_EQ(grandchild.size(), 1u);

  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] received SIGTERM, stopping 3 services"), 1u)
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] a stopping"), 1u) << "the child's STOPPING=1";
  EXPECT_EQ(launcher.count("[launch] a stopped (pid"), 1u) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] stubborn did not stop within 0.3 s, sending SIGKILL"), 1u)
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] stubborn killed"), 1u) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] all services stopped"), 1u) << launcher.output();
  for (const pid_t pid : pids) {
    EXPECT_TRUE(wait_gone(pid, 0ms)) << "pid " << pid << " outlived the launcher";
  }
  EXPECT_TRUE(wait_gone(grandchild[0], 0ms)) << "the service's own child outlived the launcher";
}

TEST_F(LaunchTest, SigkillOfTheLauncherLeavesNoOrphans) {
  const auto file = write_launch_file(Json::array({helper("a", {}), helper("b", {})}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(launcher.wait_for("[launch] a ready")) << launcher.output();
  ASSERT_TRUE(launcher.wait_for("[launch] b ready")) << launcher.output();
  const auto a = read_pids(pids_file("a"));
  const auto b = read_pids(pids_file("b"));
  ASSERT_EQ(a.size(), 1u);
  ASSERT_EQ(b.size(), 1u);
  launcher.send_signal(SIGKILL);
  EXPECT_EQ(launcher.wait_exit(), 128 + SIGKILL);
  // PR_SET_PDEATHSIG: each child got SIGTERM when the launcher died.
  EXPECT_TRUE(wait_gone(a[0]));
  EXPECT_TRUE(wait_gone(b[0]));
}

TEST_F(LaunchTest, WatchdogExpiryRestartsTheService) {
  const auto state = (dir_.path() / "starts.count").string();
  Json hanging = helper("hanging", {"--watchdog-pings", "3", "--print-env", "WATCHDOG_USEC"});
  hanging["watchdog_s"] = 0.4;
  Json healthy = helper("healthy", {});
  healthy["watchdog_s"] = 0.4;
  const auto file = write_launch_file(Json::array({hanging, healthy}));
  CapturedProcess launcher({launcher_path(), file}, env());
  const auto killed = launcher.wait_for("[launch] watchdog: hanging sent no keep-alive for 0.");
  ASSERT_TRUE(killed) << launcher.output();
  EXPECT_NE(killed->find(" s; killed (pid "), std::string::npos) << *killed;
  EXPECT_TRUE(launcher.wait_for("[hanging] WATCHDOG_USEC=400000")) << launcher.output();
  ASSERT_TRUE(launcher.wait_for("[launch] hanging exited with signal 9, restarting"))
      << launcher.output();
  ASSERT_TRUE(launcher.wait_for_count("[launch] hanging ready", 2)) << launcher.output();
  // The one that keeps pinging is left alone.
  EXPECT_EQ(launcher.count("[launch] healthy watchdog"), 0u) << launcher.output();
  EXPECT_EQ(read_pids(pids_file("healthy")).size(), 1u);
  launcher.send_signal(SIGINT);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
}

TEST_F(LaunchTest, WatchdogKillsAStoppedServiceAndRestartsIt) {
  // A SIGSTOPped process cannot act on SIGTERM or SIGABRT; the watchdog's SIGKILL still ends it.
  Json frozen = helper("frozen", {});
  frozen["watchdog_s"] = 0.5;
  const auto file = write_launch_file(Json::array({frozen}));
  CapturedProcess launcher({launcher_path(), file}, env());
  const auto ready = launcher.wait_for("[launch] frozen ready (pid ");
  ASSERT_TRUE(ready) << launcher.output();
  const pid_t first = pid_in_line(*ready);
  ASSERT_GT(first, 0);
  ASSERT_EQ(::kill(first, SIGSTOP), 0);
  const auto stopped_at = std::chrono::steady_clock::now();
  const auto killed = launcher.wait_for("[launch] watchdog: frozen sent no keep-alive for 0.", 5s);
  ASSERT_TRUE(killed) << launcher.output();
  EXPECT_NE(killed->find("; killed (pid " + std::to_string(first) + ")"), std::string::npos)
      << *killed;
  ASSERT_TRUE(launcher.wait_for("[launch] frozen exited with signal 9, restarting in 0.05 s (1/5)"))
      << launcher.output();
  const auto again = launcher.wait_for_line(
      [&](std::string_view line) {
        return line.starts_with("[launch] frozen ready (pid ") && pid_in_line(line) != first;
      },
      5s);
  ASSERT_TRUE(again) << launcher.output();
  // The last ping came at most half an interval before the stop: killed within 0.5 s of it, up
  // again after the 0.05 s back-off.
  EXPECT_LT(std::chrono::steady_clock::now() - stopped_at, 2s) << launcher.output();
  EXPECT_TRUE(wait_gone(first, 0ms));
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
}

TEST_F(LaunchTest, WatchdogTriggerKillsTheService) {
  Json asking = helper("asking", {"--watchdog-trigger"});
  asking["watchdog_s"] = 5;
  asking["restart"] = "never";
  const auto file = write_launch_file(Json::array({asking}));
  CapturedProcess launcher({launcher_path(), file}, env());
  EXPECT_EQ(launcher.wait_exit(), 1) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] watchdog: asking asked for a watchdog failure "
                           "(WATCHDOG=trigger); killed (pid "),
            1u)
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] asking exited with signal 9, not restarting"), 1u)
      << launcher.output();
}

TEST_F(LaunchTest, ReadyTimeoutCountsAsFailure) {
  Json silent = helper("silent", {"--no-ready"});
  silent["ready_timeout_s"] = 0.2;
  silent["restart"] = "never";
  const auto file = write_launch_file(Json::array({silent}));
  CapturedProcess launcher({launcher_path(), file}, env());
  EXPECT_EQ(launcher.wait_exit(), 1) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] silent not ready within 0.2 s, stopping it"), 1u)
      << launcher.output();
  EXPECT_EQ(launcher.count("[launch] silent exited with signal 15, not restarting"), 0u);
  EXPECT_EQ(launcher.count("[launch] silent exited with status 0, not restarting"), 1u)
      << launcher.output();
}

TEST_F(LaunchTest, SimpleServiceIsUpWhenStarted) {
  Json simple = helper("simple", {"--no-ready"});
  simple["type"] = "simple";
  simple["ready_timeout_s"] = 0.1;  // not used for type simple
  const auto file = write_launch_file(Json::array({simple}));
  CapturedProcess launcher({launcher_path(), file}, env());
  ASSERT_TRUE(launcher.wait_for("[launch] simple started")) << launcher.output();
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.count("not ready"), 0u) << launcher.output();
}

TEST_F(LaunchTest, NotifiesItsOwnSupervisorOnceEverythingIsUp) {
  // The launcher under systemd (or under another launcher): READY=1 once all services are up.
  const auto outer = write_launch_file(Json::array({helper("x", {}), helper("y", {})}));
  Json inner_service = {{"name", "inner"}, {"command", {launcher_path(), outer}}};
  const auto nested = dir_.write("nested.json", Json{{"services", {inner_service}}}.dump());
  CapturedProcess launcher({launcher_path(), nested.string()}, env());
  ASSERT_TRUE(launcher.wait_for("[launch] inner ready")) << launcher.output();
  // The inner launcher's messages come over a pipe, its READY=1 over its socket: either first.
  EXPECT_TRUE(launcher.wait_for("[inner] [launch] x ready")) << launcher.output();
  EXPECT_TRUE(launcher.wait_for("[inner] [launch] y ready")) << launcher.output();
  ASSERT_TRUE(launcher.wait_for("[launch] inner status: 2 of 2 services up")) << launcher.output();
  launcher.send_signal(SIGTERM);
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] inner stopping"), 1u) << launcher.output();
  for (const char* name : {"x", "y"}) {
    for (const pid_t pid : read_pids(pids_file(name))) {
      EXPECT_TRUE(wait_gone(pid, 0ms));
    }
  }
}

TEST_F(LaunchTest, PrintShowsExpandedCommandLines) {
  Json a = {{"name", "a"},
            {"command", {"${APO_BIN_DIR}/apo-a", "--config", "two words"}},
            {"environment", {{"APO_DOMAIN_ID", "4"}}}};
  Json b = {{"name", "b"}, {"command", {"/bin/true"}}};
  const auto file = write_launch_file(Json::array({a, b}));
  const auto program = dir_.write("apo-a", "#!/bin/sh\n");
  std::filesystem::permissions(program, std::filesystem::perms::owner_all);
  const std::string bin = dir_.path().string();
  CapturedProcess launcher({launcher_path(), file, "--print"}, {{"APO_BIN_DIR", bin}});
  ASSERT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.lines(),
            (std::vector<std::string>{"a: APO_DOMAIN_ID=4 " + bin + "/apo-a --config 'two words'",
                                      "b: /bin/true"}));
}

TEST_F(LaunchTest, OnlyRunsTheNamedServices) {
  Json missing = {{"name", "missing"}, {"command", {"/nonexistent/apo-missing"}}};
  const auto file = write_launch_file(Json::array({helper("a", {"--exit", "0"}), missing}));
  CapturedProcess launcher({launcher_path(), file, "--only", "a"}, env());
  EXPECT_EQ(launcher.wait_exit(), 0) << launcher.output();
  EXPECT_EQ(launcher.count("[launch] a exited with status 0"), 1u) << launcher.output();
  EXPECT_EQ(launcher.count("missing"), 0u) << launcher.output();

  CapturedProcess unknown({launcher_path(), file, "--only", "a,nope"}, env());
  EXPECT_EQ(unknown.wait_exit(), 2) << unknown.output();
  EXPECT_TRUE(unknown.wait_for("--only nope: no such service")) << unknown.output();
}

TEST_F(LaunchTest, MissingProgramIsAnErrorBeforeAnythingStarts) {
  Json missing = {{"name", "missing"}, {"command", {"/nonexistent/apo-missing"}}};
  const auto file = write_launch_file(Json::array({helper("a", {}), missing}));
  CapturedProcess launcher({launcher_path(), file}, env());
  EXPECT_EQ(launcher.wait_exit(), 2) << launcher.output();
  EXPECT_EQ(launcher.lines(),
            std::vector<std::string>{"apo launch: " + file +
                                     ": services[1].command[0]: \"/nonexistent/apo-missing\" is "
                                     "not an executable file"});
  EXPECT_TRUE(read_pids(pids_file("a")).empty());
}

TEST_F(LaunchTest, MalformedFileExitsWithCode2) {
  const auto file = dir_.write("bad.json", R"({"services": [{"name": "a", "command": ["x"],
                                                            "restart": 1}]})");
  CapturedProcess launcher({launcher_path(), file.string()}, env());
  EXPECT_EQ(launcher.wait_exit(), 2);
  EXPECT_EQ(launcher.lines(), std::vector<std::string>{"apo launch: " + file.string() +
                                                       ": services[0].restart: expected a "
                                                       "string, got number"});
}

TEST_F(LaunchTest, UsageErrors) {
  CapturedProcess none({launcher_path()}, env());
  EXPECT_EQ(none.wait_exit(), 2);
  EXPECT_TRUE(none.wait_for("no launch file given"));
  CapturedProcess bad_option({launcher_path(), "x.json", "--frobnicate"}, env());
  EXPECT_EQ(bad_option.wait_exit(), 2);
  EXPECT_TRUE(bad_option.wait_for("unknown option --frobnicate"));
  CapturedProcess help({launcher_path(), "--help"}, env());
  EXPECT_EQ(help.wait_exit(), 0);
  EXPECT_TRUE(help.wait_for("usage: apo launch FILE"));
}

TEST_F(LaunchTest, PrintReportsAProgramThatDoesNotExist) {
  Json missing = {{"name", "missing"}, {"command", {"/nonexistent/apo-missing", "--config", "x"}}};
  Json unknown = {{"name", "unknown"}, {"command", {"apo-no-such-program"}}};
  Json fine = {{"name", "fine"}, {"command", {"/bin/true"}}};
  const auto file = write_launch_file(Json::array({missing, fine, unknown}));
  CapturedProcess print({launcher_path(), file, "--print"}, env());
  EXPECT_EQ(print.wait_exit(), 2) << print.output();
  // Every command line is still shown, and every missing program named.
  EXPECT_EQ(print.count("missing: /nonexistent/apo-missing --config x"), 1u) << print.output();
  EXPECT_EQ(print.count("fine: /bin/true"), 1u) << print.output();
  EXPECT_EQ(print.count("apo launch: " + file +
                        ": services[0].command[0]: \"/nonexistent/apo-missing\" is not an "
                        "executable file"),
            1u)
      << print.output();
  EXPECT_EQ(print.count("apo launch: " + file +
                        ": services[2].command[0]: \"apo-no-such-program\" is not an executable "
                        "file in PATH"),
            1u)
      << print.output();
}

TEST_F(LaunchTest, ShippedLaunchFilesParse) {
  // Against a bin directory of stand-ins, so that this needs no service to be built: the first
  // --print names the missing programs, which then exist, and a second --print passes.
  const std::filesystem::path dir = std::filesystem::path(APO_SOURCE_DIR) / "deploy" / "launch";
  const std::filesystem::path bin = dir_.path() / "bin";
  std::filesystem::create_directories(bin);
  std::vector<std::pair<std::string, std::string>> environment = env();
  environment.emplace_back("APO_BIN_DIR", bin.string());
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".json") {
      continue;
    }
    ++files;
    CapturedProcess first({launcher_path(), entry.path().string(), "--print"}, environment);
    const auto status = first.wait_exit();
    ASSERT_TRUE(status == 0 || status == 2) << entry.path() << "\n" << first.output();
    for (const std::string& line : first.lines()) {
      const std::string marker = ".command[0]: \"" + bin.string() + "/";
      const size_t at = line.find(marker);
      if (line.starts_with("apo launch: ") && at != std::string::npos) {
        const std::string name = line.substr(
            at + marker.size(), line.find('"', at + marker.size()) - (at + marker.size()));
        const auto stub = dir_.write("bin/" + name, "#!/bin/sh\n");
        std::filesystem::permissions(stub, std::filesystem::perms::owner_all);
      }
    }
    CapturedProcess print({launcher_path(), entry.path().string(), "--print"}, environment);
    EXPECT_EQ(print.wait_exit(), 0) << entry.path() << "\n" << print.output();
  }
  EXPECT_GT(files, 0u);
}

}  // namespace
}  // namespace apo::launch::testing
