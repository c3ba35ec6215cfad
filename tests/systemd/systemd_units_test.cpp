// The systemd units of deploy/systemd as configured for this build tree: each passes
// `systemd-analyze verify`, and each unit's ExecStart= line, with its EnvironmentFile= applied,
// comes up and stops cleanly when run through the launcher (systemd is not PID 1 here).
// Units are listed by deploy/CMakeLists.txt, which generates one only when its executable
// exists, so new services are covered as they land.

#include <poll.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <sys/socket.h>
#include <sys/stat.h>

#include "launch_process.hpp"
#include "unit_file.hpp"

namespace apo::systemd_test {
namespace {

using Json = nlohmann::json;
using launch::testing::CapturedProcess;
using launch::testing::TempDir;
using namespace std::chrono_literals;

// The units configured for the build tree, for installation, and their templates.
std::filesystem::path unit_dir() { return APO_UNIT_DIR; }
std::filesystem::path install_unit_dir() { return APO_INSTALL_UNIT_DIR; }
std::filesystem::path template_dir() { return APO_TEMPLATE_DIR; }

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The units generated for this build tree, template instances by name.
std::vector<std::string> generated_units() {
  std::vector<std::string> units;
  std::istringstream in(read_file(APO_UNIT_LIST));
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty()) {
      units.push_back(line);
    }
  }
  return units;
}

std::vector<std::string> generated_services() {
  std::vector<std::string> services;
  for (const std::string& unit : generated_units()) {
    if (unit.ends_with(".service")) {
      services.push_back(unit);
    }
  }
  return services;
}

UnitFile load_unit(const std::string& unit) {
  return UnitFile::parse(read_file(unit_dir() / unit_file_name(unit)));
}

// "apo-recognizer@pcl.service" -> "recognizer@pcl".
std::string service_name(const std::string& unit) {
  std::string name = unit.substr(0, unit.rfind('.'));
  return name.starts_with("apo-") ? name.substr(4) : name;
}

// A UDP port nobody on this host uses right now, so the test's discovery server never collides
// with a real one or with a parallel test.
int free_udp_port() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof(addr);
  const bool bound = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                     ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) == 0;
  ::close(fd);
  return bound ? ntohs(addr.sin_port) : -1;
}

// Whether process `pid` has a UDP socket bound to `port` (from /proc/net/udp and its fds).
bool has_udp_port(pid_t pid, int port) {
  std::vector<std::string> inodes;
  std::error_code error;
  const auto fd_dir = std::filesystem::path("/proc") / std::to_string(pid) / "fd";
  for (const auto& fd : std::filesystem::directory_iterator(fd_dir, error)) {
    const auto target = std::filesystem::read_symlink(fd.path(), error).string();
    if (target.starts_with("socket:[")) {
      inodes.push_back(target.substr(8, target.size() - 9));
    }
  }
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::istringstream in(read_file(table));
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
      fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode;
      const size_t colon = local.rfind(':');
      if (colon == std::string::npos || std::stoi(local.substr(colon + 1), nullptr, 16) != port) {
        continue;
      }
      if (std::find(inodes.begin(), inodes.end(), inode) != inodes.end()) {
        return true;
      }
    }
  }
  return false;
}

// Polls `condition` (a /proc lookup: nothing to wait on) until it holds or `timeout` passes.
bool eventually(const std::function<bool()>& condition, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return false;
    }
    ::poll(nullptr, 0, 20);
  }
  return true;
}

std::string escape_dollars(const std::string& text) {
  std::string out;
  for (const char c : text) {
    out += c;
    if (c == '$') {
      out += '$';
    }
  }
  return out;
}

// The settings of systemd/hardening.conf without its comments, as deploy_files.cmake puts them
// into the units.
std::string hardening_settings() {
  std::istringstream in(read_file(template_dir() / "hardening.conf"));
  std::string settings;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && std::isalpha(static_cast<unsigned char>(line[0]))) {
      settings += line + "\n";
    }
  }
  return settings;
}

TEST(SystemdUnitsTest, AlwaysPresentUnitsAreGenerated) {
  const auto units = generated_units();
  for (const char* unit : {"apo.target", "apo-discovery.service"}) {
    EXPECT_NE(std::find(units.begin(), units.end(), unit), units.end()) << unit;
    EXPECT_TRUE(std::filesystem::exists(unit_dir() / unit)) << unit;
    EXPECT_TRUE(std::filesystem::exists(install_unit_dir() / unit)) << unit;
  }
  EXPECT_TRUE(std::filesystem::exists(unit_dir() / "apo.env"));
}

class UnitTest : public ::testing::TestWithParam<std::string> {};

TEST_P(UnitTest, PassesSystemdAnalyzeVerify) {
  const std::string analyze = APO_SYSTEMD_ANALYZE;
  if (analyze.empty() || analyze.ends_with("-NOTFOUND")) {
    GTEST_SKIP() << "systemd-analyze is not installed";
  }
  // An instance is verified by naming it beside its template.
  CapturedProcess verify({analyze, "verify", (unit_dir() / GetParam()).string()});
  EXPECT_EQ(verify.wait_exit(30s), 0) << verify.output();
  EXPECT_EQ(verify.output(), "") << "systemd-analyze verify complained";
}

TEST_P(UnitTest, HasTheProjectSettings) {
  const std::string unit = GetParam();
  const UnitFile file = load_unit(unit);
  if (!unit.ends_with(".service")) {
    EXPECT_EQ(file.get("Install", "WantedBy"), "multi-user.target");
    return;
  }
  EXPECT_EQ(file.get("Unit", "PartOf"), "apo.target");
  EXPECT_EQ(file.get("Install", "WantedBy"), "apo.target");
  EXPECT_EQ(file.get("Service", "Restart"), "on-failure");
  EXPECT_TRUE(file.get("Service", "RestartSec"));
  EXPECT_EQ(file.get("Service", "TimeoutStopSec"), "10");
  EXPECT_EQ(file.get("Service", "EnvironmentFile"), (unit_dir() / "apo.env").string());
  if (unit == "apo-discovery.service") {
    EXPECT_EQ(file.get("Service", "Type"), "simple");
    EXPECT_EQ(file.get("Service", "KillSignal"), "SIGINT");
  } else {
    EXPECT_EQ(file.get("Service", "Type"), "notify");
    EXPECT_EQ(file.get("Service", "NotifyAccess"), "main");
    EXPECT_EQ(file.get("Service", "WatchdogSec"), "5");
    EXPECT_EQ(file.get("Service", "KillSignal"), "SIGTERM");
    EXPECT_TRUE(file.get("Service", "ExecStart")->starts_with(APO_BIN_DIR_PATH "/apo-"));
  }
}

// `systemd-analyze security --offline=yes FILE` rates the unit file as systemd would load it; the
// overall exposure (0 safe .. 10 unsafe) must be at most 3.0 ("OK") for the build tree's unit
// and for the installed one.
TEST_P(UnitTest, ScoresAtMostThreeInSystemdAnalyzeSecurity) {
  const std::string unit = GetParam();
  if (!unit.ends_with(".service")) {
    GTEST_SKIP() << "systemd-analyze security rates services only";
  }
  const std::string analyze = APO_SYSTEMD_ANALYZE;
  if (analyze.empty() || analyze.ends_with("-NOTFOUND")) {
    GTEST_SKIP() << "systemd-analyze is not installed";
  }
  for (const auto& dir : {unit_dir(), install_unit_dir()}) {
    const auto file = dir / unit_file_name(unit);
    SCOPED_TRACE(file.string());
    CapturedProcess security(
        {analyze, "security", "--offline=yes", "--threshold=30", "--no-pager", file.string()});
    const auto status = security.wait_exit(60s);
    const std::string output = security.output();
    // "→ Overall exposure level for apo-planner.service: 1.0 OK 🙂"
    const size_t at = output.find("Overall exposure level for ");
    ASSERT_NE(at, std::string::npos) << output;
    const size_t colon = output.find(": ", at);
    ASSERT_NE(colon, std::string::npos) << output;
    const double exposure = std::stod(output.substr(colon + 2));
    EXPECT_LE(exposure, 3.0) << output;
    EXPECT_EQ(status, 0) << output;  // --threshold=30: exposure above 3.0 is an error
  }
}

TEST_P(UnitTest, IsSandboxedAndStartLimited) {
  const std::string unit = GetParam();
  if (!unit.ends_with(".service")) {
    GTEST_SKIP();
  }
  for (const auto& dir : {unit_dir(), install_unit_dir()}) {
    SCOPED_TRACE(dir.string());
    const std::string text = read_file(dir / unit_file_name(unit));
    const UnitFile file = UnitFile::parse(text);
    EXPECT_EQ(file.get("Unit", "StartLimitIntervalSec"), "60");
    EXPECT_EQ(file.get("Unit", "StartLimitBurst"), "5");
    EXPECT_EQ(file.get("Service", "ProtectSystem"), "strict");
    EXPECT_EQ(file.get("Service", "PrivateDevices"), "yes");  // keeps the host's /dev/shm
    // Empty: no capability at all (an empty assignment, which UnitFile reads as unset).
    EXPECT_NE(text.find("\nCapabilityBoundingSet=\n"), std::string::npos);
    EXPECT_FALSE(file.get("Service", "CapabilityBoundingSet"));
    EXPECT_EQ(file.get("Service", "NoNewPrivileges"), "yes");
    EXPECT_EQ(file.get("Service", "StateDirectory"), "apo");
    EXPECT_EQ(file.get("Service", "IPAddressDeny"), "any");
    EXPECT_EQ(file.get("Service", "IPAddressAllow"), "localhost");
  }
}

TEST_P(UnitTest, InstalledUnitUsesInstallPaths) {
  const std::string unit = GetParam();
  const std::string text = read_file(install_unit_dir() / unit_file_name(unit));
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.find(APO_BUILD_DIR), std::string::npos) << "points into the build tree";
  if (unit.ends_with(".service")) {
    const UnitFile file = UnitFile::parse(text);
    EXPECT_EQ(file.get("Service", "User"), "apo");
    EXPECT_EQ(file.get("Service", "EnvironmentFile"), APO_INSTALL_ENV_FILE);
  }
}

INSTANTIATE_TEST_SUITE_P(Generated, UnitTest, ::testing::ValuesIn(generated_units()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name;
                           for (const char c : info.param) {
                             name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
                           }
                           return name;
                         });

// Runs `units` (files in `unit_dir`) as their ExecStart= lines with their EnvironmentFile=
// applied, through the launcher; checks each comes up (READY=1 for Type=notify; for Type=simple
// started, and the discovery server listening) and stops cleanly on SIGTERM.
void run_units_under_launcher(const std::filesystem::path& unit_dir,
                              const std::vector<std::string>& units) {
  TempDir dir;
  const int discovery_port = free_udp_port();
  ASSERT_GT(discovery_port, 0);
  // This test's own DDS domain and discovery port, so that parallel tests and a real
  // deployment are never disturbed.
  const Environment overrides = {{"APO_DOMAIN_ID", std::to_string(1 + ::getpid() % 200)},
                                 {"APO_DISCOVERY_PORT", std::to_string(discovery_port)}};
  Json services = Json::array();
  std::map<std::string, std::string> types;
  for (const std::string& unit : units) {
    SCOPED_TRACE(unit);
    const UnitFile file = UnitFile::parse(read_file(unit_dir / unit_file_name(unit)));
    Environment environment;
    for (std::string env_file : file.get_all("Service", "EnvironmentFile")) {
      const bool optional = env_file.starts_with("-");
      env_file = resolve_specifiers(env_file.substr(optional ? 1 : 0), unit);
      ASSERT_TRUE(optional || std::filesystem::exists(env_file)) << env_file;
      for (const auto& [name, value] : parse_environment_file(read_file(env_file))) {
        environment[name] = value;
      }
    }
    for (const auto& [name, value] : overrides) {
      environment[name] = value;
    }
    const auto exec_start = file.get_all("Service", "ExecStart");
    ASSERT_EQ(exec_start.size(), 1u);
    const auto argv = split_command_line(resolve_specifiers(exec_start[0], unit), environment);
    ASSERT_FALSE(argv.empty());

    const std::string type = file.get("Service", "Type").value_or("simple");
    Json service = {
        {"name", service_name(unit)},
        {"command", Json::array()},
        {"environment", Json::object()},
        {"type", type},
        {"restart", "never"},  // a failure must show, not be retried
        {"ready_timeout_s", 60},
        {"stop_signal", file.get("Service", "KillSignal").value_or("SIGTERM")},
        {"stop_timeout_s", parse_timespan_s(file.get("Service", "TimeoutStopSec").value_or("10"))}};
    for (const std::string& word : argv) {
      service["command"].push_back(escape_dollars(word));
    }
    for (const auto& [name, value] : environment) {
      service["environment"][name] = escape_dollars(value);
    }
    if (const auto watchdog = file.get("Service", "WatchdogSec")) {
      service["watchdog_s"] = parse_timespan_s(*watchdog);
    }
    types[service_name(unit)] = type;
    services.push_back(service);
  }
  ASSERT_FALSE(services.empty());
  const auto launch_file = dir.write("units.json", Json{{"services", services}}.dump(2));

  CapturedProcess launcher({launch::testing::launcher_path(), launch_file.string()},
                           {{"XDG_RUNTIME_DIR", dir.path().string()}});
  std::map<std::string, pid_t> pids;
  for (const auto& [name, type] : types) {
    SCOPED_TRACE(name);
    std::string expected = "[launch] ";
    expected += name;
    expected += type == "notify" ? " ready (pid" : " started (pid";
    const auto line = launcher.wait_for(expected, 60s);
    ASSERT_TRUE(line) << launcher.output();
    pids[name] = launch::testing::pid_in_line(*line);
  }
  // A Type=simple unit says nothing; the discovery server must at least listen on its port.
  if (pids.contains("discovery")) {
    EXPECT_TRUE(eventually([&] { return has_udp_port(pids["discovery"], discovery_port); }, 10s))
        << "the discovery server does not listen on UDP port " << discovery_port << "\n"
        << launcher.output();
  }
  EXPECT_EQ(launcher.count(" exited with "), 0u) << launcher.output();

  launcher.send_signal(SIGTERM);
  ASSERT_EQ(launcher.wait_exit(60s), 0) << launcher.output();
  for (const auto& [name, pid] : pids) {
    EXPECT_EQ(launcher.count("[launch] " + name + " stopped (pid " + std::to_string(pid)), 1u)
        << name << " did not stop cleanly\n"
        << launcher.output();
    EXPECT_TRUE(launch::testing::wait_gone(pid, 0ms)) << name;
  }
  EXPECT_EQ(launcher.count("did not stop within"), 0u) << launcher.output();
}

TEST(SystemdUnitsTest, GeneratedUnitsRunUnderTheLauncher) {
  run_units_under_launcher(unit_dir(), generated_services());
}

// Every service template, including those whose binaries do not exist yet: configured here as
// CMake would, with each binary replaced by the sd_notify test helper, so the Type=notify path
// (READY=1, WatchdogSec= pings, stop on SIGTERM) and each template's ExecStart= are exercised.
TEST(SystemdUnitsTest, EveryServiceTemplateRunsWithAStandInBinary) {
  TempDir dir;
  const auto bin = dir.path() / "bin";
  const auto units = dir.path() / "units";
  std::filesystem::create_directories(bin);
  std::filesystem::create_directories(units);
  const std::map<std::string, std::string> values = {
      {"@APO_BIN_DIR@", bin.string()},
      {"@APO_CONFIG_DIR@", dir.path().string()},
      {"@APO_ENV_FILE@", (unit_dir() / "apo.env").string()},
      {"@APO_DOC_URL@", "file:///dev/null"},
      {"@APO_USER_SETTINGS@", ""},
      {"@APO_FAST_DISCOVERY_SERVER@", "/usr/bin/fast-discovery-server"},
      {"@APO_HARDENING@", hardening_settings()}};
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(template_dir())) {
    const std::string file = entry.path().filename().string();
    if (!file.ends_with(".service.in") || file == "apo-discovery.service.in") {
      continue;
    }
    std::string text = read_file(entry.path());
    for (const auto& [placeholder, value] : values) {
      for (size_t at = text.find(placeholder); at != std::string::npos;
           at = text.find(placeholder, at + value.size())) {
        text.replace(at, placeholder.size(), value);
      }
    }
    ASSERT_EQ(text.find('@' + std::string("APO_")), std::string::npos)
        << file << ": unknown placeholder";
    const std::string unit_file = file.substr(0, file.size() - 3);
    std::ofstream(units / unit_file) << text;
    const std::string unit =
        unit_file.find("@.") != std::string::npos ? "apo-recognizer@pcl.service" : unit_file;
    names.push_back(unit);
    // The stand-in for the binary ExecStart names.
    const std::string exec = UnitFile::parse(text).get("Service", "ExecStart").value();
    const std::string program = resolve_specifiers(exec.substr(0, exec.find(' ')), unit);
    std::filesystem::create_symlink(APO_LAUNCH_TEST_HELPER, program);
  }
  ASSERT_GE(names.size(), 7u);
  const std::string analyze = APO_SYSTEMD_ANALYZE;
  for (const std::string& unit : names) {
    if (!analyze.empty()) {
      CapturedProcess verify({analyze, "verify", (units / unit).string()});
      EXPECT_EQ(verify.wait_exit(30s), 0) << unit << "\n" << verify.output();
      EXPECT_EQ(verify.output(), "") << unit << ": systemd-analyze verify complained";
    }
  }
  run_units_under_launcher(units, names);
}

}  // namespace
}  // namespace apo::systemd_test
